"""Loading scenarios: from a built-in name, a file, a mapping or a Scenario, with overrides."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from ballooncomp.core.errors import ConfigError, explain
from ballooncomp.core.files import read_config_file
from ballooncomp.scenario import builtin as scenarios
from ballooncomp.scenario.models import Scenario
from ballooncomp.scenario.overrides import apply_overrides


def scenario_data(source: str | Path | Mapping[str, Any] | Scenario) -> tuple[dict[str, Any], str]:
    """The raw data of a scenario source, and a label for error messages."""
    if isinstance(source, Scenario):
        return source.to_dict(), f"scenario {source.name!r}"
    if isinstance(source, Mapping):
        return dict(source), "the given mapping"
    if isinstance(source, str) and source in scenarios.BUILTIN:
        return scenarios.builtin(source), f"built-in scenario {source!r}"
    path = Path(source)
    if not path.exists():
        raise ConfigError(
            [
                f"no scenario file {str(source)!r} and no built-in scenario of that name; "
                f"built-ins: {', '.join(scenarios.BUILTIN)}"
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
        data = apply_overrides(data, overrides)
    try:
        return Scenario.model_validate(data)
    except ValidationError as error:
        raise ConfigError(explain(error, Scenario), label) from None
