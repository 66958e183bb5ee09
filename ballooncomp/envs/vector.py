"""The native vector environment: E balloons in E independent environments, one numpy batch."""

from __future__ import annotations

import numbers
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ballooncomp.envs.observation import Observer, balloon_space
from ballooncomp.envs.simulator import Simulator
from ballooncomp.envs.single import InvalidActionError, action_space, describe_actions
from ballooncomp.scenario import Scenario, load_scenario

# The unsigned integer type of each signed one (same size): a view, not a copy.
_UNSIGNED = {
    np.dtype(t).char: np.dtype(t.replace("int", "uint"))
    for t in ("int8", "int16", "int32", "int64")
}
_UNSIGNED[np.dtype(np.intp).char] = np.dtype(np.uintp)

_MODES = {
    "nextstep": AutoresetMode.NEXT_STEP,
    "next_step": AutoresetMode.NEXT_STEP,
    "disabled": AutoresetMode.DISABLED,
}


def _seeds(seed: int | list[int | None] | None, count: int) -> list[int | None]:
    if seed is None:
        return [None] * count
    if isinstance(seed, numbers.Integral):  # numpy integers too, as drawn from a Generator
        return [int(seed) + i for i in range(count)]
    seeds = list(seed)
    if len(seeds) != count:
        raise ValueError(f"got {len(seeds)} seeds for {count} environments; give one each")
    return seeds


class BalloonVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`~ballooncomp.envs.single.BalloonEnv`, stepped as one batch.

    Its observations, rewards, terminations and truncations equal, step for step, those of
    ``num_envs`` single environments seeded ``seed, seed + 1, ...`` (what
    ``gymnasium.make_vec(..., vectorization_mode="sync")`` builds), without a Python loop over
    environments. Its infos are leaner: only ``position`` (see below).

    Autoreset: ``next_step`` (Gymnasium's default; the step after an episode ends resets that
    environment and returns its first observation with reward 0) or ``disabled`` (reset
    finished environments yourself with ``reset(options={"reset_mask": mask})``). Declared in
    ``metadata["autoreset_mode"]``.

    ``info["position"]`` is (E, 3) float64; :meth:`results` gives the competition results.
    Observation entries that do not change between steps (station positions, static winds,
    the task's fixed goals, and the vertical speeds, which change only at a launch) are
    read-only arrays shared between steps: copy them before writing into them. The others are
    fresh arrays every step.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        scenario: str | Path | dict | Scenario = "paper",
        render_mode: str | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        **overrides: Any,
    ) -> None:
        mode = _MODES.get(str(getattr(autoreset_mode, "value", autoreset_mode)).lower())
        if mode is None:
            raise ValueError(
                f"autoreset_mode {autoreset_mode!r} is not supported; use 'next_step' or 'disabled'"
            )
        if render_mode not in (None, "rgb_array"):
            raise ValueError(
                f"render_mode {render_mode!r} is not supported; use 'rgb_array' or None"
            )
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.num_envs = int(num_envs)
        self.scenario = load_scenario(scenario, **overrides)
        self.sim = Simulator(self.scenario, self.num_envs, 1)
        self.observer = Observer(self.sim)
        self.render_mode = render_mode
        self.single_observation_space = balloon_space(self.sim)
        self.single_action_space = action_space(self.sim)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs: list[np.random.Generator] = []
        self._done = np.zeros(self.num_envs, dtype=bool)
        self._has_task_action = self.sim.task_actions > 1
        self._limits = (
            np.array([self.sim.world.num_actions, self.sim.task_actions])
            if self._has_task_action
            else self.sim.world.num_actions
        )
        self._trajectories: list[list[np.ndarray]] = []
        self._figure = None

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Reset every environment, or those of ``options["reset_mask"]`` (a bool array).

        ``seed``: an int seeds env i with seed + i (as a single env would be seeded); a list
        gives each env its own seed, None keeping an env's current generator.
        """
        super().reset(seed=seed if isinstance(seed, int) else None)
        mask = None if options is None else options.get("reset_mask")
        if mask is not None:
            if not self._rngs:
                raise ResetNeeded("reset_mask needs a first full reset: call envs.reset(seed=...)")
            if not (
                isinstance(mask, np.ndarray)
                and mask.dtype == np.bool_
                and mask.shape == (self.num_envs,)
            ):
                raise ValueError(
                    f"options['reset_mask'] must be a bool numpy array of shape ({self.num_envs},), got {mask!r}"
                )
            ids = np.flatnonzero(mask)
        else:
            ids = np.arange(self.num_envs)
        if seed is not None or not self._rngs:
            seeds = _seeds(seed, self.num_envs)
            if not self._rngs:
                self._rngs = [seeding.np_random(s)[0] for s in seeds]
            else:
                for env in ids:
                    if seeds[env] is not None:
                        self._rngs[env] = seeding.np_random(seeds[env])[0]
        self.sim.reset(ids, self._rngs)
        self._done[ids] = False
        if self.render_mode:
            self._record(ids, reset=True)
        return self._observe(), self._info()

    def step(
        self, actions: Any
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._rngs:
            raise ResetNeeded("step() called before reset(): call envs.reset(seed=...) first")
        vertical, task_action = self._split(actions)
        autoreset = self.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
        if not autoreset and self._done.any():
            raise ResetNeeded(
                f"environments {np.flatnonzero(self._done).tolist()} have ended: reset them with "
                "reset(options={'reset_mask': mask}) before stepping (autoreset is disabled)"
            )
        reward, terminated, truncated, _, _ = self.sim.step(vertical, task_action)
        reward, terminated, truncated = reward[:, 0], terminated[:, 0], truncated[:, 0]
        restarted = self._done if autoreset else None
        if restarted is not None and restarted.any():
            ids = np.flatnonzero(restarted)
            self.sim.reset(ids, self._rngs)
            # The simulator's arrays may be read-only (a batch of one): make new ones.
            reward = np.where(restarted, 0.0, reward)
            terminated = terminated & ~restarted
            truncated = truncated & ~restarted
        self._done = terminated | truncated
        if self.render_mode:
            self._record(np.flatnonzero(restarted) if restarted is not None else [], reset=True)
        return self._observe(), reward, terminated, truncated, self._info()

    def _split(self, actions: Any) -> tuple[np.ndarray, np.ndarray | None]:
        values = np.asarray(actions)
        shape = (self.num_envs, 2) if self._has_task_action else (self.num_envs,)
        if values.shape != shape or values.dtype.kind not in "iu":
            raise InvalidActionError(
                f"actions must be an integer array of shape {shape}, got "
                f"{values.dtype} {values.shape}; each action is {describe_actions(self.sim)}"
            )
        # Seen as unsigned, a negative action is huge: one comparison checks both ends.
        unsigned = values.view(_UNSIGNED.get(values.dtype.char, values.dtype))
        limits = self._limits
        if np.count_nonzero(unsigned >= limits):
            env = int(
                np.flatnonzero((unsigned >= limits).reshape(self.num_envs, -1).any(axis=1))[0]
            )
            raise InvalidActionError(
                f"actions[{env}] = {values[env].tolist()} is outside the action space; each "
                f"action is {describe_actions(self.sim)}"
            )
        if self._has_task_action:
            return values[:, 0:1], values[:, 1:2]
        return values[:, None], None

    def _observe(self) -> dict[str, np.ndarray]:
        return {name: value[:, 0] for name, value in self.observer.batch().items()}

    def _info(self) -> dict[str, Any]:
        return {"position": self.sim.world.coords[:, :, 0].T.copy()}

    def results(self) -> np.ndarray:
        """Each environment's competition result now, (E,) float (NaN: no result).

        Read it when an episode ends (before the autoreset step) to rank or score flights.
        """
        return self.sim.task.results(self.sim.world)[:, 0]

    def set_wind(self, wind: Any) -> None:
        """Replace the wind mid-episode, from the next step on: a scenario's ``wind`` mapping
        (validated as in a file), a WindField or a WindSchedule, with the same stations."""
        self.sim.set_wind(wind)

    # -------------------------------------------------------------- render
    def _record(self, reset_ids: Any, reset: bool) -> None:
        positions = self.sim.world.coords[:, :, 0].T.copy()
        if not self._trajectories:
            self._trajectories = [[p] for p in positions]
            return
        reset_set = set(np.atleast_1d(reset_ids).tolist())
        for env, position in enumerate(positions):
            if env in reset_set:
                self._trajectories[env] = [position]
            else:
                self._trajectories[env].append(position)

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One frame per environment (rgb_array), each the three-panel flight picture."""
        if self.render_mode is None:
            return None
        from ballooncomp.envs.render import figure_of

        if self._figure is None:
            self._figure = figure_of(self.sim)
        winds = self.sim.world.station_winds()
        return tuple(
            self._figure.draw([np.array(path)], winds=winds[env])
            for env, path in enumerate(self._trajectories)
        )

    def close_extras(self, **kwargs: Any) -> None:
        self._figure = None
