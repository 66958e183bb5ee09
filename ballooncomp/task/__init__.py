"""The task plug-in contract (:mod:`~ballooncomp.task.contract`), its geometry helpers, the
registry of tasks and the competition scoring formula.

A plug-in imports what it needs from here::

    from ballooncomp.task import ObservationKey, Task, TaskConfig, TaskStep, distance
"""

from ballooncomp.task.contract import (
    Batch,
    Drawing,
    ObservationKey,
    Part,
    Point,
    Task,
    TaskConfig,
    TaskStep,
    Unit,
    constant,
)
from ballooncomp.task.geometry import as_point, distance, squared_distance, squared_limit

__all__ = [
    "Batch",
    "Drawing",
    "ObservationKey",
    "Part",
    "Point",
    "Task",
    "TaskConfig",
    "TaskStep",
    "Unit",
    "as_point",
    "constant",
    "distance",
    "squared_distance",
    "squared_limit",
]
