"""`ballooncomp benchmark`: every task learned and flown by each algorithm, one table."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ballooncomp.cli.common import (
    Address,
    Backend,
    comma_names,
    console,
    progress_line,
    user_errors,
)
from ballooncomp.core.errors import UserError


def _names(text: str, option: str) -> list[str]:
    names = comma_names(text) or []
    if not names:
        raise UserError(f"{option}: give one or more names, comma-separated")
    return names


@user_errors
def benchmark_command(
    out: Annotated[
        Path, typer.Option(help="The benchmark folder: benchmark.json, .md, .png and runs/.")
    ] = Path("runs/benchmark"),
    tasks: Annotated[
        str | None,
        typer.Option(help="Comma-separated task ids (default: every registered task)."),
    ] = None,
    algos: Annotated[
        str,
        typer.Option(
            help="Comma-separated algorithms: ours, sb3 (the \\[peers] extra), random, hover, "
            "climb-then-descend, planner, mpc, oracle, or one registered; random and the "
            "condition's ceiling (the planner; the oracle under forecast) always run (they "
            "define the normalised score)."
        ),
    ] = "ours",
    seeds: Annotated[int, typer.Option(min=1, max=1000, help="Seeds per learner.")] = 5,
    steps: Annotated[
        int,
        typer.Option(min=1, max=10**9, help="Training steps per task and seed (the budget)."),
    ] = 300_000,
    episodes: Annotated[
        int, typer.Option(min=1, max=100_000, help="Test episodes per task, algorithm and seed.")
    ] = 100,
    conditions: Annotated[
        str,
        typer.Option(
            help="Comma-separated conditions: reference (the task's reference scenario as it "
            "is), forecast (the briefing observed, each episode's truth drawn with errors; the "
            "oracle is the score's 1), thermal (a hot-air balloon that answers late), fleet "
            "(eight balloons a world, learners trained on the points of their rank "
            "among them; each flight still scored on its own result)."
        ),
    ] = "reference",
    jobs: Annotated[int, typer.Option(min=1, max=256, help="Rows side by side.")] = 1,
    backend: Backend = "local",
    address: Address = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue an interrupted benchmark in --out.")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
) -> None:
    """Benchmark the catalogue: each task's reference scenario (under each condition) learned by
    each algorithm within the step budget, then flown on test episodes; the normalised score
    puts the random pilot at 0 and the ceiling at 1 (docs/benchmark.md). Writes benchmark.json, benchmark.md and
    benchmark.png in --out, row by row, so --resume continues where it stopped."""
    from ballooncomp.benchmark.suite import run_benchmark
    from ballooncomp.benchmark.table import TABLE

    with progress_line("benchmark", counted=True, quiet=quiet) as update:

        def show(done: int, total: int, label: str) -> None:
            update(total=total, completed=done, detail=label)

        data = run_benchmark(
            out,
            tasks=None if tasks is None else _names(tasks, "--tasks"),
            algos=_names(algos, "--algos"),
            seeds=seeds,
            budget=steps,
            episodes=episodes,
            jobs=jobs,
            backend=backend,
            address=address,
            resume=resume,
            progress=None if quiet else show,
            conditions=_names(conditions, "--conditions"),
        )
    console.print(
        f"{len(data['rows'])} rows in {out / 'benchmark.json'}; the table: {out / TABLE}",
        highlight=False,
    )
