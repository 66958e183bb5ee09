"""What every command of the `ballooncomp` command line shares: consoles, errors, options."""

from __future__ import annotations

import contextlib
import functools
import math
from collections.abc import Callable, Iterator, Sequence
from typing import Annotated, Any, Literal, NoReturn

import typer
from gymnasium.error import Error as GymnasiumError
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from ballooncomp.core.errors import ConfigError, UserError, os_error_message
from ballooncomp.core.files import parse_text
from ballooncomp.core.schema import SEED_LIMIT
from ballooncomp.task import registry

console = Console()
err = Console(stderr=True)

#: every Typer app's help markup: Markdown joins a docstring's lines into paragraphs that rich
#: then wraps to the terminal's width (typer's "rich" mode keeps the source's line breaks after
#: the first paragraph, which breaks lines mid-sentence); `\\[extra]` still shows "[extra]"
MARKUP: Literal["markdown"] = "markdown"


def comma_names(text: str | None) -> list[str] | None:
    """An option's comma-separated names, blanks dropped; None where the option was not given."""
    return None if text is None else [name.strip() for name in text.split(",") if name.strip()]


@contextlib.contextmanager
def progress_line(
    label: str, total: int | None = None, *, counted: bool = False, quiet: bool = False
) -> Iterator[Callable[..., None]]:
    """The one progress line of long commands: ``label``, a bar, ``done/total`` when
    ``counted``, a detail and the time elapsed, on stderr, gone when the work ends. Yields
    ``update(completed=..., total=..., description=..., detail=...)``; ``quiet``: none shown."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    columns = [TextColumn("[bold]{task.description}"), BarColumn()]
    columns += [MofNCompleteColumn()] if counted else []
    columns += [TextColumn("{task.fields[detail]}"), TimeElapsedColumn()]
    with Progress(*columns, console=err, transient=True, disable=quiet) as progress:
        job = progress.add_task(label, total=total, detail="")
        yield lambda **changes: progress.update(job, **changes)


USER_ERRORS = (
    UserError,
    registry.UnknownTaskError,
    registry.TaskLoadError,
    GymnasiumError,
)  # OSError too: see user_errors


def fail(message: str) -> NoReturn:
    """One clear message on stderr and exit code 2: bad input, no traceback."""
    err.print(f"[bold red]error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(2)


def print_table(
    title: str, columns: Sequence[str], rows: Sequence[Sequence[str]], failed: Sequence[int] = ()
) -> None:
    """Rows of plain text: a rich table on a terminal (rows ``failed`` in red); piped or
    redirected, plain columns two spaces apart, every cell whole, so that ``grep`` and scripts
    read full rows (rich would fit them into 80 columns, cutting cells)."""
    if console.is_terminal:
        table = Table(title=title)
        for column in columns:
            table.add_column(column, overflow="fold")  # a long cell folds, never cut
        for number, cells in enumerate(rows):
            table.add_row(*map(escape, cells), style="red" if number in failed else None)
        console.print(table)
        return
    widths = [max(map(len, column)) for column in zip(columns, *rows, strict=True)]
    for cells in [columns, *rows]:
        typer.echo("  ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)).rstrip())


def finite(value: float) -> float:
    if not math.isfinite(value):
        raise typer.BadParameter(f"{value} is not a finite number")
    return value


def seed_option(help: str) -> Any:
    """A seed option, bounded as every seed is: an integer in [0, 2³²)."""
    return typer.Option(min=0, max=SEED_LIMIT - 1, help=help)


def user_errors(command: Callable[..., Any]) -> Callable[..., Any]:
    """Turn the library's errors about bad input into :func:`fail`."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return command(*args, **kwargs)
        except OSError as error:
            fail(os_error_message(error))
        except USER_ERRORS as error:
            fail(str(error))

    return wrapper


def parse_settings(settings: list[str]) -> dict[str, Any]:
    """``KEY=VALUE`` pairs (values in YAML: numbers, lists, strings) into overrides."""
    overrides: dict[str, Any] = {}
    for setting in settings:
        key, sep, value = setting.partition("=")
        if not sep or not key:
            fail(f"--set {setting!r}: write KEY=VALUE, e.g. --set task.radius=0.05")
        try:
            overrides[key.strip()] = parse_text(value, "yaml", f"--set {setting!r}:")
        except ConfigError as error:
            fail(f"{error.problems[0]} (the value is read as YAML)")
    return overrides


Settings = Annotated[
    list[str],
    typer.Option(
        "--set",
        help="Override a scenario field, KEY=VALUE (dotted path or alias), e.g. "
        "--set vertical_speed=0.25 --set task.radius=0.05. Repeatable.",
    ),
]

#: where independent jobs run (``ballooncomp.core.parallel``), for the commands that run many
Backend = Annotated[
    str,
    typer.Option(
        help="local (a process pool) or ray (the \\[ray] extra: Ray tasks, on --address's "
        "cluster or a local Ray)."
    ),
]
Address = Annotated[
    str | None,
    typer.Option(help="A Ray cluster's address (--backend ray); default: a local Ray."),
]
