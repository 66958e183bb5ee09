"""The physics of ballooncomp. Imports numpy only: no gymnasium, pettingzoo, torch or typer."""

from ballooncomp.world.forecast import Forecast
from ballooncomp.world.schedule import WindRandomization, WindSchedule
from ballooncomp.world.site import Site
from ballooncomp.world.thermal import MAX_SPEED_MS, Ambient, Envelope, ThermalBalloon
from ballooncomp.world.wind import (
    GridWind,
    LayerWind,
    StationWind,
    WindField,
    wind_vectors,
    with_table,
)
from ballooncomp.world.world import (
    CLIMB,
    MAX_FELT_STEPS,
    NOT_FELT,
    World,
    WorldStep,
    any_true,
    balloons_where,
    copy_into,
    put_rows,
    restore_arrays,
    rows_of,
)

__all__ = [
    "CLIMB",
    "MAX_FELT_STEPS",
    "MAX_SPEED_MS",
    "NOT_FELT",
    "Ambient",
    "Envelope",
    "Forecast",
    "GridWind",
    "LayerWind",
    "Site",
    "StationWind",
    "ThermalBalloon",
    "WindField",
    "WindRandomization",
    "WindSchedule",
    "World",
    "WorldStep",
    "any_true",
    "balloons_where",
    "copy_into",
    "put_rows",
    "restore_arrays",
    "rows_of",
    "wind_vectors",
    "with_table",
]
