"""Loading scenarios: from a built-in name, a file, a mapping or a Scenario, with overrides."""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import TypeAdapter, ValidationError

from ballooncomp.core.errors import ConfigError, UnknownOptionError, explain
from ballooncomp.core.files import atomic_copy, confined, inside, read_config_file
from ballooncomp.scenario.builtin import BUILTIN, REFERENCE_PREFIX, is_name, named
from ballooncomp.scenario.models import Scenario
from ballooncomp.scenario.overrides import apply_overrides
from ballooncomp.task import registry
from ballooncomp.weather import WindConfig

#: short keyword overrides of every scenario → dotted paths; each task adds its own
#: (``Task.aliases``, e.g. ``goal`` → ``task.goal`` for JDG)
SCENARIO_ALIASES = {"vertical_speed": "balloon.vertical_speed", "start": "balloon.start"}


def scenario_data(source: str | Path | Mapping[str, Any] | Scenario) -> tuple[dict[str, Any], str]:
    """The raw data of a scenario source, and a label for error messages."""
    if isinstance(source, Scenario):
        return source.to_dict(), f"scenario {source.name!r}"
    if isinstance(source, Mapping):
        return dict(source), "the given mapping"
    if isinstance(source, str):
        try:
            found = named(source)
        except (registry.UnknownTaskError, registry.TaskLoadError) as error:
            raise ConfigError([str(error)]) from None
        if found is not None:
            return found
    path = Path(source)
    if not path.exists():
        raise ConfigError(
            [
                f"no scenario file {str(source)!r} and no built-in scenario of that name; "
                f"built-ins: {', '.join(BUILTIN)}, or a task's id (or {REFERENCE_PREFIX}<task id>) "
                "for its reference scenario"
            ]
        )
    data = read_config_file(path)
    if not isinstance(data, Mapping):
        raise ConfigError(
            [f"{path} must hold a mapping of scenario fields, got {type(data).__name__}"]
        )
    return {"name": path.stem, **data}, str(path)


def load_scenario(
    source: str | Path | Mapping[str, Any] | Scenario = "paper", **overrides: Any
) -> Scenario:
    """Load and validate a scenario; ``overrides`` set fields by alias or dotted path.

    >>> load_scenario("paper", vertical_speed=0.25).balloon.vertical_speed
    0.25
    >>> load_scenario("paper", **{"task.radius": 0.05}).task.params.radius
    0.05
    """
    data, label = scenario_data(source)
    # Files a scenario names (soundings, model grids) are found beside the scenario file.
    is_file = (
        isinstance(source, str | Path)
        and not isinstance(source, Scenario)
        and Path(source).is_file()
    )
    context = {"base": str(Path(source).resolve().parent)} if is_file else None
    return _validated(data, overrides, label, context)


def _validated(
    data: dict[str, Any], overrides: Mapping[str, Any], label: str, context: dict[str, str] | None
) -> Scenario:
    if overrides:
        data = apply_overrides(data, overrides, _aliases(data, overrides))
    try:
        return Scenario.model_validate(data, context=context)
    except ValidationError as error:
        raise ConfigError(explain(error, Scenario), label) from None


def aliases(task_id: Any) -> dict[str, str]:
    """The short override keywords of a scenario flying ``task_id``: the scenario's and the task's."""
    try:
        task = registry.get_task(str(task_id))
    except (registry.UnknownTaskError, registry.TaskLoadError):
        return dict(SCENARIO_ALIASES)  # the scenario's validation names the bad id
    return {**SCENARIO_ALIASES, **task.aliases}


def _aliases(data: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, str]:
    """The aliases that apply to ``overrides``; a key that is neither an alias nor a dotted path
    into a scenario field is refused, as Python refuses an unexpected keyword argument."""
    task = data.get("task")
    task_id = overrides.get("task.id", task.get("id") if isinstance(task, Mapping) else None)
    known = aliases(task_id)
    for key in overrides:
        if known.get(key, key).split(".")[0] not in Scenario.model_fields:
            fields = ", ".join([*Scenario.model_fields, *known])
            raise UnknownOptionError(
                f"unexpected keyword argument {key!r}: not a scenario field, a dotted path into "
                f"one, or an alias; use one of {fields} (e.g. balloon.vertical_speed)"
            )
    return known


def load_shared_scenario(
    source: str | Mapping[str, Any],
    folder: Path,
    label: str | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> Scenario:
    """A scenario that a shared file names (a run's config and checkpoints, a competition file
    and its output): a built-in name, ``task:<id>``, a scenario file in ``folder`` (relative to
    it) or a mapping. Every file read for it — the scenario file, the soundings and model grids
    it names (relative to ``folder``, or to the scenario file beside them) — must lie in
    ``folder``, links followed, or it is refused unread."""
    folder = Path(folder).resolve()
    base = folder
    try:
        if isinstance(source, str | Path) and not is_name(str(source)):
            source = confined(
                folder, folder / source, "the folder of the file that names it", str(source)
            )
            base = source.parent
        data, found = scenario_data(source)
    except ConfigError as error:  # said of the file that names it
        raise ConfigError(error.problems, label or error.source) from None
    context = {"base": str(base), "within": str(folder)}
    return _validated(data, overrides or {}, label or found, context)


#: the folder in which a run directory or a competition's output keeps the wind files it carries
WINDS = "winds"
_WIND: TypeAdapter[WindConfig] = TypeAdapter(WindConfig)


def carry_wind_files(
    data: dict[str, Any], folder: Path, copy: bool = True, written: list[Path] | None = None
) -> dict[str, Any]:
    """A scenario's data (``Scenario.to_dict``) with the files its winds read (soundings, model
    grids: ``files()`` of its wind and forecast configs) in ``folder``, named relative to it: one already
    inside keeps its place, any other is copied to ``folder/winds/<name>-<digest><suffix>``
    (the same content once; appended to ``written``), or with ``copy`` false only named so. A
    run directory and a competition's output carry their winds so: they read the same wherever
    they are moved, and reading them never leaves their folder (:func:`load_shared_scenario`)."""
    carried = dict(data)
    for key in ("wind", "forecast"):  # the wind flown and the one briefed
        if data.get(key) is None:
            continue
        wind = _WIND.validate_python(data[key])  # paths only: no file is read here
        renamed = {file: _carried(Path(file), Path(folder), copy, written) for file in wind.files()}
        carried[key] = wind.with_files(renamed).model_dump(mode="json", exclude_none=True)
    return carried


def _carried(source: Path, folder: Path, copy: bool, written: list[Path] | None) -> str:
    if inside(folder, source):
        return source.resolve().relative_to(folder.resolve()).as_posix()
    if not source.is_file():
        raise ConfigError(
            [f"{source}: the wind file is gone or is not a regular file; it cannot be carried"]
        )
    with source.open("rb") as stream:
        digest = hashlib.file_digest(stream, "sha256").hexdigest()[:10]
    target = folder / WINDS / f"{source.stem}-{digest}{source.suffix}"
    if copy and not (target.is_file() and inside(folder, target)):
        atomic_copy(source, target)
        if written is not None:
            written.append(target)
    return f"{WINDS}/{target.name}"
