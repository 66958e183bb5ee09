"""The task plug-in contract (:mod:`~ballooncomp.task.contract`), its geometry helpers, the
plug-in kit (marks, declarations, scoring areas, observation entries), the registry of tasks
and the competition scoring formula.

A plug-in imports what it needs from here::

    from ballooncomp.task import ObservationKey, Task, TaskConfig, TaskStep, distance
    from ballooncomp.task import MARK_SIZE, Marks, marker_step  # a task that drops markers
"""

from ballooncomp.task.areas import (
    AREA_SIZE,
    AreaConfig,
    Box,
    BoxConfig,
    Cylinder,
    CylinderConfig,
    areas_vector,
    inside_any,
)
from ballooncomp.task.contract import (
    Batch,
    Drawing,
    Learning,
    Limit,
    ObservationKey,
    Part,
    Point,
    Task,
    TaskConfig,
    TaskStep,
    Unit,
    constant,
    within,
)
from ballooncomp.task.declarations import (
    DECLARED_SIZE,
    Declaration,
    LaunchChoice,
    RingConfig,
    candidates_around,
    candidates_observation,
    candidates_shown,
)
from ballooncomp.task.entries import LaunchPoints, ShownState, steps_left
from ballooncomp.task.geometry import as_point, distance, squared_distance, squared_limit
from ballooncomp.task.marks import (
    DROP,
    FIRST_CHOICE,
    MARK_SIZE,
    BestTrackPoint,
    Marks,
    dropping,
    marker_step,
)

__all__ = [
    "AREA_SIZE",
    "DECLARED_SIZE",
    "DROP",
    "FIRST_CHOICE",
    "MARK_SIZE",
    "AreaConfig",
    "Batch",
    "BestTrackPoint",
    "Box",
    "BoxConfig",
    "Cylinder",
    "CylinderConfig",
    "Declaration",
    "Drawing",
    "LaunchChoice",
    "LaunchPoints",
    "Learning",
    "Limit",
    "Marks",
    "ObservationKey",
    "Part",
    "Point",
    "RingConfig",
    "ShownState",
    "Task",
    "TaskConfig",
    "TaskStep",
    "Unit",
    "areas_vector",
    "as_point",
    "candidates_around",
    "candidates_observation",
    "candidates_shown",
    "constant",
    "distance",
    "dropping",
    "inside_any",
    "marker_step",
    "squared_distance",
    "squared_limit",
    "steps_left",
    "within",
]
