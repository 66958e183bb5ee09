"""The task registry: task ids → Task classes, loaded lazily from entry points.

Plug-ins (the built-ins included) declare themselves in the entry-point group
``ballooncomp.tasks``::

    [project.entry-points."ballooncomp.tasks"]
    pdg = "my_package.pdg:PilotDeclaredGoal"

Nothing is imported until a task is asked for, so a broken plug-in costs nothing until used, and
then it is reported by name without breaking the others. :func:`register_task` adds a task from
code (tests, notebooks) under the same rules.
"""

from __future__ import annotations

import difflib
import importlib
import warnings
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ballooncomp.task import Task

GROUP = "ballooncomp.tasks"


class UnknownTaskError(KeyError):  # a KeyError: a missing key in a mapping of ids
    """No task is registered under this id."""

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0])


class TaskLoadError(ImportError):
    """A registered task could not be imported."""


@dataclass
class _Entry:
    task_id: str
    target: str  # "module:Attr", or a description for tasks registered from code
    source: str  # where it came from: a distribution name or "register_task()"
    loaded: type[Task] | None = field(default=None, repr=False)


_entries: dict[str, _Entry] = {}
_scanned = False


def _scan() -> None:
    """Read the entry points once (cheap: no plug-in is imported)."""
    global _scanned
    if _scanned:
        return
    _scanned = True
    for point in entry_points(group=GROUP):
        dist = getattr(point, "dist", None)
        source = f"{dist.name} {dist.version}" if dist is not None else "unknown distribution"
        _add(_Entry(point.name, point.value, source))


def _add(entry: _Entry) -> None:
    existing = _entries.get(entry.task_id)
    if existing is not None:
        same_place = (existing.target, existing.source) == (entry.target, entry.source)
        if same_place and entry.loaded is None:
            return  # the same entry point seen twice (e.g. an editable install): not a clash
        if same_place and entry.loaded is existing.loaded:
            return  # the same class registered again
        warnings.warn(
            f"task id {entry.task_id!r} is registered twice: {existing.target} (from "
            f"{existing.source}) and {entry.target} (from {entry.source}); using the latter",
            stacklevel=3,
        )
    _entries[entry.task_id] = entry


def register_task(task_id: str, task: type[Task] | str, *, source: str = "register_task()") -> None:
    """Register a Task class (or a ``"module:Class"`` string) under ``task_id``."""
    from ballooncomp.task import Task

    _scan()
    if isinstance(task, str):
        _add(_Entry(task_id, task, source))
        return
    if not (isinstance(task, type) and issubclass(task, Task)):
        raise TypeError(
            f"register_task({task_id!r}, ...) needs a subclass of ballooncomp.task.Task, got {task!r}"
        )
    target = f"{task.__module__}:{task.__qualname__}"
    _add(_Entry(task_id, target, source, loaded=task))


def task_ids() -> list[str]:
    """Every registered task id, sorted. Imports nothing."""
    _scan()
    return sorted(_entries)


def get_task(task_id: str) -> type[Task]:
    """The Task class registered as ``task_id``, imported on first use."""
    _scan()
    entry = _entries.get(task_id)
    if entry is None:
        close = difflib.get_close_matches(str(task_id), task_ids(), n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise UnknownTaskError(
            f"unknown task id {task_id!r}; {hint}known task ids: "
            f"{', '.join(task_ids()) or 'none'} (`ballooncomp tasks` lists them, with their sources)"
        )
    if entry.loaded is None:
        entry.loaded = _load(entry)
    return entry.loaded


def _load(entry: _Entry) -> type[Task]:
    from ballooncomp.task import Task

    module_name, _, attr = entry.target.partition(":")
    try:
        obj = importlib.import_module(module_name)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except Exception as error:
        raise TaskLoadError(
            f"task plug-in {entry.task_id!r} ({entry.target}, from {entry.source}) failed to "
            f"load: {type(error).__name__}: {error}"
        ) from error
    if not (isinstance(obj, type) and issubclass(obj, Task)):
        raise TaskLoadError(
            f"task plug-in {entry.task_id!r} ({entry.target}, from {entry.source}) is not a "
            "subclass of ballooncomp.task.Task"
        )
    return obj


def task_sources() -> dict[str, tuple[str, str]]:
    """Task id → (target, source) for every registered task. Imports nothing."""
    _scan()
    return {task_id: (e.target, e.source) for task_id, e in sorted(_entries.items())}
