"""E environments × N balloons as E·N slots: the batch a parameter-sharing trainer steps.

Like the native vector env with autoreset off, but each environment flies N balloons of one
world. A balloon whose flight ended waits, frozen, until every balloon of its environment has
ended or the environment runs out of time; then the whole environment is reset. Each step tells
which slots were flying at its start (``info["active"]``): only their transitions are real.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.utils import seeding

from ballooncomp.envs.observation import Observer
from ballooncomp.envs.simulator import Simulator
from ballooncomp.envs.single import InvalidActionError, describe_actions
from ballooncomp.scenario import Scenario, load_scenario


class BalloonBatch:
    """``num_envs`` worlds of ``num_balloons`` balloons; observations and actions per slot."""

    def __init__(
        self, num_envs: int, num_balloons: int, scenario: str | Path | dict | Scenario = "paper"
    ) -> None:
        self.scenario = load_scenario(scenario)
        self.sim = Simulator(self.scenario, num_envs, num_balloons)
        self.observer = Observer(self.sim)
        self.num_worlds, self.num_balloons = num_envs, num_balloons
        self.num_envs = num_envs * num_balloons  # slots, as a vector env counts environments
        self._rngs: list[np.random.Generator] = []
        self._waiting = np.zeros((num_envs, num_balloons), dtype=bool)

    def _observe(self) -> dict[str, np.ndarray]:
        return {
            name: value.reshape(self.num_envs, *value.shape[2:])
            for name, value in self.observer.batch().items()
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict, dict]:
        """Reset every world (with ``seed``: world i seeded seed + i). With
        ``options["reset_mask"]`` (per slot), mark those slots as waiting; a world resets once
        all its slots wait."""
        mask = None if options is None else options.get("reset_mask")
        if mask is None:
            self._rngs = [
                seeding.np_random(None if seed is None else seed + i)[0]
                for i in range(self.num_worlds)
            ]
            self.sim.reset(slice(None), self._rngs)
            self._waiting[:] = False
        else:
            self._waiting |= np.asarray(mask, dtype=bool).reshape(self._waiting.shape)
            self._reset_finished()
        return self._observe(), {}

    def _reset_finished(self) -> None:
        finished = self._waiting.all(axis=1)
        if finished.any():
            ids = np.flatnonzero(finished)
            self.sim.reset(ids, self._rngs)
            self._waiting[ids] = False

    def step(self, actions: np.ndarray) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray, dict]:
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,) or actions.dtype.kind not in "iu":
            raise InvalidActionError(
                f"actions must be integers of shape ({self.num_envs},), got {actions.dtype} {actions.shape}"
            )
        outside = (actions < 0) | (actions >= self.sim.world.num_actions)
        if outside.any():  # the world would wrap a negative action round, not refuse it
            slot = int(np.flatnonzero(outside)[0])
            raise InvalidActionError(
                f"actions[{slot}] = {actions[slot]} is outside the action space; each action is "
                f"{describe_actions(self.sim)}"
            )
        active = ~self._waiting.reshape(-1)
        outcome = self.sim.step(actions.reshape(self.num_worlds, self.num_balloons))
        # Waiting balloons are not alive: the task gives them no reward and no ending.
        return (
            self._observe(),
            outcome.reward.reshape(-1),
            outcome.terminated.reshape(-1),
            outcome.truncated.reshape(-1),
            {"active": active},
        )
