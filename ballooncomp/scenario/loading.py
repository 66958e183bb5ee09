"""Loading scenarios: from a built-in name, a file, a mapping or a Scenario, with overrides."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from ballooncomp.core.errors import ConfigError, UnknownOptionError, explain
from ballooncomp.core.files import read_config_file
from ballooncomp.scenario.builtin import BUILTIN, REFERENCE_PREFIX, builtin, reference
from ballooncomp.scenario.models import Scenario
from ballooncomp.scenario.overrides import apply_overrides
from ballooncomp.task import registry

#: short keyword overrides of every scenario → dotted paths; each task adds its own
#: (``Task.aliases``, e.g. ``goal`` → ``task.goal`` for JDG)
SCENARIO_ALIASES = {"vertical_speed": "balloon.vertical_speed", "start": "balloon.start"}


def scenario_data(source: str | Path | Mapping[str, Any] | Scenario) -> tuple[dict[str, Any], str]:
    """The raw data of a scenario source, and a label for error messages."""
    if isinstance(source, Scenario):
        return source.to_dict(), f"scenario {source.name!r}"
    if isinstance(source, Mapping):
        return dict(source), "the given mapping"
    if isinstance(source, str) and source in BUILTIN:
        return builtin(source), f"built-in scenario {source!r}"
    if isinstance(source, str) and source.startswith(REFERENCE_PREFIX):
        task_id = source.removeprefix(REFERENCE_PREFIX)
        try:
            return reference(task_id), f"the reference scenario of task {task_id!r}"
        except (registry.UnknownTaskError, registry.TaskLoadError) as error:
            raise ConfigError([str(error)]) from None
    path = Path(source)
    if not path.exists():
        raise ConfigError(
            [
                f"no scenario file {str(source)!r} and no built-in scenario of that name; "
                f"built-ins: {', '.join(BUILTIN)}, or {REFERENCE_PREFIX}<task id> for a task's "
                "reference scenario"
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
    if overrides:
        data = apply_overrides(data, overrides, _aliases(data, overrides))
    # Files a scenario names (soundings, model grids) are found beside the scenario file.
    is_file = (
        isinstance(source, str | Path)
        and not isinstance(source, Scenario)
        and Path(source).is_file()
    )
    context = {"base": str(Path(source).resolve().parent)} if is_file else None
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


def load_shared_scenario(data: Mapping[str, Any], folder: Path, label: str) -> Scenario:
    """A scenario from a file someone shared (a competition's marks, a run directory): the
    files it names (soundings, model grids) are found in ``folder`` and refused outside it."""
    context = {"base": str(Path(folder).resolve()), "within": str(Path(folder).resolve())}
    try:
        return Scenario.model_validate(dict(data), context=context)
    except ValidationError as error:
        raise ConfigError(explain(error, Scenario), label) from None
