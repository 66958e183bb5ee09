"""One world and one task over a batch: the part every front end shares.

A front end (single, vector, parallel) is a view of a :class:`Simulator`: it turns actions into
arrays, calls :meth:`Simulator.step`, and presents the arrays it gets back in its own API.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
from pydantic import BaseModel, ValidationError

from ballooncomp.core.errors import ConfigError, explain
from ballooncomp.scenario import Scenario, WindConfig
from ballooncomp.task import Batch, Task, registry
from ballooncomp.world import WindField, WindSchedule, World


class _WindHolder(BaseModel):
    """Lets error messages name fields below ``wind``."""

    wind: WindConfig


# Read-only (1, 1) flags for a batch of one.
_FLAGS = {flag: np.full((1, 1), flag) for flag in (False, True)}
for _flag in _FLAGS.values():
    _flag.flags.writeable = False


class Outcome(NamedTuple):
    """One step's result per balloon, each (E, N).

    ``terminated``: the flight ended by the rules: it ``left`` the cube, or the task
    ``finished`` it. ``truncated``: still flying when the scenario's ``max_steps`` ran out.
    """

    reward: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    left: np.ndarray  # left the cube this step (part of terminated)
    finished: np.ndarray  # finished by the task this step (part of terminated)


class Simulator:
    """The batched world and its task for E environments × N balloons."""

    def __init__(self, scenario: Scenario, num_envs: int = 1, num_balloons: int = 1) -> None:
        self.scenario = scenario
        randomization = scenario.wind_randomization
        self.world = World(
            scenario.build_wind(),
            num_envs,
            num_balloons,
            max_steps=scenario.max_steps,
            actions=scenario.actions,
            randomization=None if randomization is None else randomization.build(),
        )
        task_class = registry.get_task(scenario.task.id)
        self.task: Task = task_class(
            scenario.task.params, Batch(num_envs, num_balloons, scenario.max_steps)
        )
        self.start = np.array(scenario.balloon.start, dtype=np.float64)
        self.vertical_speed = float(scenario.balloon.vertical_speed)
        self._single = num_envs * num_balloons == 1
        self._no_task_action = (
            np.zeros((num_envs, num_balloons), dtype=np.intp) if self.task_actions > 1 else None
        )

    @property
    def num_envs(self) -> int:
        return self.world.num_envs

    @property
    def num_balloons(self) -> int:
        return self.world.num_balloons

    @property
    def task_actions(self) -> int:
        return type(self.task).task_actions

    def set_wind(self, wind: WindField | WindSchedule | Mapping[str, Any]) -> None:
        """Replace the wind from the next step on: a field, a schedule, or a scenario's ``wind``
        mapping (validated as in a scenario file). The stations and lookup must stay the same."""
        if isinstance(wind, Mapping):
            try:
                wind = _WindHolder.model_validate({"wind": dict(wind)}).wind.build()
            except ValidationError as error:
                raise ConfigError(explain(error, _WindHolder)) from None
        self.world.set_wind(wind)

    def reset(self, env_ids: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Launch new episodes in ``env_ids`` (indices or a slice).

        ``rngs[env]`` is environment ``env``'s generator: a sequence over all E envs, indexed
        only where a random draw is needed (so resetting costs nothing per env otherwise).
        """
        self.world.reset(env_ids, self._launch_points(env_ids, rngs), self.vertical_speed, rngs)
        self.task.reset(self.world, env_ids, rngs)

    def _launch_points(self, env_ids: Any, rngs: Sequence[np.random.Generator]) -> np.ndarray:
        """The scenario's start, or points drawn in its launch area: (3,) or (k, N, 3)."""
        area = self.scenario.balloon.launch_area
        if area is None:
            return self.start
        envs = np.arange(self.num_envs)[env_ids]
        size = (self.num_balloons, 3)
        return np.array(
            [rngs[env].uniform(area.low, area.high, size=size) for env in envs]
        ).reshape(-1, *size)

    def step(self, vertical: np.ndarray, task_action: np.ndarray | None = None) -> Outcome:
        """Advance every environment one step; ``vertical`` (E, N) are climb-action indices.

        ``task_action`` (E, N) is the task's own action, when it has one; ``None`` sends 0
        ("nothing") to such a task.
        """
        if task_action is None and self._no_task_action is not None:
            task_action = self._no_task_action
        moved = self.world.step(vertical)
        verdict = self.task.step(self.world, moved.left, task_action)
        finished = verdict.finished
        alive = self.world.alive
        if self._single:  # the same bookkeeping in Python scalars: most of the cost for one
            left, done = moved.left.item(), finished.item()
            if done:
                alive[0, 0] = False
            truncated = moved.truncated.item() and alive.item()
            return Outcome(
                verdict.reward, _FLAGS[left or done], _FLAGS[truncated], moved.left, finished
            )
        np.logical_and(alive, ~finished, out=alive)
        truncated = moved.truncated[:, None] & alive
        return Outcome(verdict.reward, moved.left | finished, truncated, moved.left, finished)
