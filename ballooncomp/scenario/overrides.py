"""Overrides of configuration fields by dotted path (``task.radius``) or alias, and nested diffs."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np
from pydantic import BaseModel

from ballooncomp.core.errors import ConfigError


def set_path(data: dict[str, Any], dotted: str, value: Any) -> None:
    """Set ``data["a"]["b"] = value`` for ``dotted == "a.b"``, creating mappings on the way."""
    keys = dotted.split(".")
    node = data
    for key in keys[:-1]:
        child = node.get(key)
        if not isinstance(child, dict):
            child = {} if child is None else dict(child) if isinstance(child, Mapping) else child
            if not isinstance(child, dict):
                raise ConfigError(
                    [f"{dotted}: {key!r} is not a mapping, cannot set {keys[-1]!r} in it"]
                )
            node[key] = child
        node = child
    node[keys[-1]] = value


def changed_fields(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[tuple[str, Any, Any]]:
    """(dotted path, old value, new value) for each leaf in which two nested mappings differ;
    a leaf missing on one side counts as None there."""
    flat_old, flat_new = _leaves(old), _leaves(new)
    return [
        (key, flat_old.get(key), flat_new.get(key))
        for key in sorted(flat_old.keys() | flat_new.keys())
        if flat_old.get(key) != flat_new.get(key)
    ]


def _leaves(data: Any, prefix: str = "") -> dict[str, Any]:
    if not isinstance(data, Mapping):
        return {prefix: data}
    leaves: dict[str, Any] = {}
    for key, value in data.items():
        leaves.update(_leaves(value, f"{prefix}.{key}" if prefix else str(key)))
    return leaves


def apply_overrides(
    data: Mapping[str, Any], overrides: Mapping[str, Any], aliases: Mapping[str, str] | None = None
) -> dict[str, Any]:
    """A deep copy of ``data`` with ``overrides`` (dotted paths, or ``aliases`` of them) applied."""
    result = json.loads(json.dumps(data, default=_jsonable))
    for key, value in overrides.items():
        set_path(result, (aliases or {}).get(key, key), _jsonable(value))
    return result


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, BaseModel):
        return value.model_dump(mode="json")
    if isinstance(value, tuple):
        return list(value)
    return value
