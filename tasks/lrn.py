"""Land Run (LRN): mark A, then B and C are logged at fixed times; the larger the triangle ABC,
the better."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from pydantic import Field

from ballooncomp.task import Batch, Learning, ObservationKey, Task, TaskConfig, TaskStep, constant
from ballooncomp.task.marks import DROP, MARK_SIZE, Marks, dropping
from ballooncomp.world import World, any_true


class LandRunConfig(TaskConfig):
    leg_steps: int = Field(
        20, ge=1, description="steps from A to B and from B to C (the legs fixed by time)"
    )
    target: float = Field(
        0.005, ge=0.0, description="the sparse reward pays 1 for a triangle this large"
    )


def triangle_area(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The area of triangles ABC on the map, marks (3, ...); NaN where a mark is missing."""
    ab, ac = b[:2] - a[:2], c[:2] - a[:2]
    return 0.5 * np.abs(ab[0] * ac[1] - ab[1] * ac[0])


class LandRun(Task):
    """Drop marker A; the logger marks B ``leg_steps`` later and C ``leg_steps`` after B; the
    result is the area of triangle ABC on the map (larger). C ends the flight; a flight that
    ends before C has no result.

    Task action: 0 nothing, 1 mark A. Sparse reward: 1 at C for an area of at least ``target``.

    The paper's wind blows along one line (east low, west high), so every triangle there is
    flat (area 0): the task's reference scenario turns the wind with altitude.
    """

    Config = LandRunConfig
    better = "larger"
    task_actions = 2
    name = "Land Run"
    #: learned from the flight's end back along the planner's flight, on its result: the
    #: vertical speed's curriculum did not learn it at 300,000 steps (docs/benchmark.md)
    learning = Learning("along_plan", "result")
    result_description = "area of triangle ABC"
    result_unit = "area"
    aliases = {"leg_steps": "task.leg_steps"}
    result_scale = 0.05

    @classmethod
    def reference(cls) -> dict[str, Any]:
        return {
            "wind": {
                "kind": "layers",
                "altitudes": [0.0, 0.5, 1.0],
                "direction_deg": [0.0, 90.0, 180.0],
                "speed": [0.01, 0.02, 0.03],
            }
        }

    @classmethod
    def scenario_problems(cls, config: LandRunConfig, scenario: Any) -> list:
        if 2 * config.leg_steps >= scenario.max_steps:
            return [
                (
                    ("leg_steps",),
                    f"two legs of {config.leg_steps} steps do not fit in "
                    f"max_steps {scenario.max_steps}; shorten them",
                )
            ]
        return []

    def __init__(self, config: LandRunConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self.marks = Marks(3, self.shape)
        self._nobody = constant(np.zeros(self.shape, dtype=bool))

    def observation_keys(self) -> dict[str, ObservationKey]:
        return {"marks": ObservationKey((3 * MARK_SIZE,), 0.0, 1.0, "marks A, B, C, made")}

    def observe(self, world: World) -> dict[str, np.ndarray]:
        return {"marks": self.marks.observe()}

    def reset(self, world: World, env_ids: Any, rngs: Sequence[np.random.Generator]) -> None:
        self.marks.reset(env_ids)

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        marks = self.marks
        if task_action is not None and any_true(task_action == DROP):
            first = dropping(world, left, task_action) & (marks.made == 0)
            marks.add(first, world.previous_coords, world)
        if marks.none_made():  # nobody has marked A: nothing to log, no flight ends
            return TaskStep(np.zeros(self.shape), self._nobody)
        # B and C: logged track points, where the balloon is when each leg's time is up
        since = world.steps[:, None] - marks.last_step()
        logged = world.alive & (marks.made >= 1) & (since == self.config.leg_steps)
        if not any_true(logged):
            return TaskStep(np.zeros(self.shape), logged)
        marks.add(logged, world.coords, world)
        done = logged & (marks.made == 3)
        good = done & (self.results(world) >= self.config.target)
        return TaskStep(good.astype(np.float64), done)

    def results(self, world: World) -> np.ndarray:
        if self.marks.none_made():  # no marker, no result: nothing to compute
            return np.full(self.shape, np.nan)
        return triangle_area(*(self.marks.mark(k) for k in range(3)))

    def flight_record(self, env: int, balloon: int) -> dict[str, Any]:
        return {"marks": self.marks.record(env, balloon)}
