"""The single-balloon Gymnasium environment: a batch of one over the shared simulator."""

from __future__ import annotations

import operator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import InvalidAction, ResetNeeded

from ballooncomp.envs.observation import Observer, balloon_space
from ballooncomp.envs.simulator import Simulator
from ballooncomp.scenario import Scenario, load_scenario

_ACTION_NAMES = {2: "0 (descend) or 1 (ascend)", 3: "0 (descend), 1 (hold) or 2 (ascend)"}


class InvalidActionError(InvalidAction, ValueError):
    """An action outside the action space."""


def action_space(sim: Simulator) -> spaces.Space:
    """Discrete(up/down choices), or MultiDiscrete([up/down, task action]) when the task has one."""
    vertical = sim.world.num_actions
    if sim.task_actions > 1:
        return spaces.MultiDiscrete([vertical, sim.task_actions])
    return spaces.Discrete(vertical)


def describe_actions(sim: Simulator) -> str:
    text = _ACTION_NAMES[sim.world.num_actions]
    if sim.task_actions > 1:
        return f"[vertical, task] with vertical {text} and task 0..{sim.task_actions - 1}"
    return text


def episode_info(sim: Simulator, env: int, balloon: int, terminated: bool, truncated: bool) -> dict:
    """Info for one balloon: its float64 position; at the end also its result and how it ended.

    ``result`` is the task's competition result, or None for "no result" (NaN would break
    equality checks of infos, Gymnasium's determinism check among them).
    """
    world = sim.world
    info: dict[str, Any] = {
        "position": world.coords[:, env, balloon].copy(),
        "step": int(world.steps[env]),
    }
    if terminated or truncated:
        result = float(sim.task.results(world)[env, balloon])
        info["result"] = None if np.isnan(result) else result
        left = bool(world.left_cube[env, balloon])
        info["outcome"] = "time_limit" if truncated else ("left_cube" if left else "finished")
    return info


class BalloonEnv(gym.Env):
    """Fly one hot-air balloon through a wind field to win a competition task.

    ## Description
    A balloon flies in the unit cube (z is altitude, z = 0 the ground). It cannot steer: the wind
    of the nearest station (by default) carries it horizontally, and the only control is up or
    down. Finding the altitude whose wind blows where you want to go is the whole game, as in
    real ballooning. The task (a plug-in, see ``ballooncomp tasks``) decides goals, reward and
    the end of the flight; the reference is Judge Declared Goal from the paper.

    ## Action Space
    ``Discrete(2)``: 0 descend, 1 ascend, each by ``vertical_speed`` (``actions: 3`` in the
    scenario adds "hold": 0 descend, 1 hold, 2 ascend). A task with an action of its own (e.g.
    drop a marker) makes it ``MultiDiscrete([vertical, task])``.

    ## Observation Space
    A ``Dict`` of float32 arrays (see :mod:`ballooncomp.envs.observation`):

    | key               | shape  | min | max | meaning                                  |
    |-------------------|--------|-----|-----|------------------------------------------|
    | position          | (3,)   | -1  | 2   | balloon (x, y, z)                        |
    | goal (JDG)        | (3,)   | 0   | 1   | the task's keys come here                |
    | station_positions | (S, 3) | 0   | 1   | wind stations                            |
    | station_winds     | (S, 2) | -1  | 1   | their wind (u, v) per step               |
    | vertical_speed    | (1,)   | 0   | 1   | climb/sink per step                      |

    ``gymnasium.wrappers.FlattenObservation`` gives 67 floats on the reference scenario.
    ``info["position"]`` holds the exact float64 position.

    ## Rewards
    The task's. JDG: +1 on reaching the goal (3-D distance < radius), 0 otherwise.

    ## Starting State
    The scenario's ``balloon.start``, (0.5, 0.5, 0) on the ground for the reference.

    ## Episode End
    Termination: the balloon leaves the cube (any coordinate outside [0, 1] by more than 1e-9,
    checked before the goal), or the task finishes the flight (goal reached; for XDT its own
    time limit). Truncation: ``max_steps`` steps (200 for the reference).

    ## Arguments
    ``BalloonEnv(scenario="paper", render_mode=None, **overrides)``: ``scenario`` is a built-in
    name, a YAML/TOML/JSON path, a mapping or a :class:`~ballooncomp.scenario.Scenario`;
    ``overrides`` set scenario fields, e.g. ``vertical_speed=0.25`` or ``**{"task.radius": 0.05}``.

    ## Version History
    * v0: the paper's environment, with time limits as truncation and a 1e-9 bounds tolerance.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: str | Path | dict | Scenario = "paper",
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not supported; use one of "
                f"{self.metadata['render_modes']} or None"
            )
        self.scenario = load_scenario(scenario, **overrides)
        self.sim = Simulator(self.scenario)
        self.observer = Observer(self.sim)
        self.observation_space = balloon_space(self.sim)
        self.action_space = action_space(self.sim)
        self.render_mode = render_mode
        self._vertical = np.zeros((1, 1), dtype=np.intp)
        self._task_action = np.zeros((1, 1), dtype=np.intp) if self.sim.task_actions > 1 else None
        self._ended: bool | None = None  # None: never reset
        self._trajectory: list[np.ndarray] = []
        self._figure = None
        self._window = None

    # ------------------------------------------------------------------ API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        self.sim.reset(slice(None), [self.np_random])
        self._ended = False
        self._trajectory = [self.sim.world.coords[:, 0, 0].copy()] if self.render_mode else []
        if self.render_mode == "human":
            self.render()
        return self.observer.one(), episode_info(self.sim, 0, 0, False, False)

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        if self._ended is not False:
            raise ResetNeeded(
                "step() called before reset(): call env.reset(seed=...) first"
                if self._ended is None
                else "the episode has ended (terminated or truncated): call env.reset() "
                "before stepping again"
            )
        self._set_action(action)
        reward, terminated, truncated, _, _ = self.sim.step(self._vertical, self._task_action)
        terminated, truncated = bool(terminated[0, 0]), bool(truncated[0, 0])
        self._ended = terminated or truncated
        if self.render_mode:
            self._trajectory.append(self.sim.world.coords[:, 0, 0].copy())
            if self.render_mode == "human":
                self.render()
        info = episode_info(self.sim, 0, 0, terminated, truncated)
        return self.observer.one(), float(reward[0, 0]), terminated, truncated, info

    def _set_action(self, action: Any) -> None:
        if self._task_action is None:
            try:
                value = operator.index(action)
            except TypeError:
                value = -1  # not an integer: reported below
            if 0 <= value < self.sim.world.num_actions:
                self._vertical[0, 0] = value
                return
        else:
            values = np.asarray(action)
            if (
                values.shape == (2,)
                and np.issubdtype(values.dtype, np.integer)
                and self.action_space.contains(values.astype(np.int64))
            ):
                self._vertical[0, 0], self._task_action[0, 0] = values
                return
        raise InvalidActionError(
            f"action {action!r} is not in the action space {self.action_space}; "
            f"use {describe_actions(self.sim)}"
        )

    def set_wind(self, wind: Any) -> None:
        """Replace the wind mid-episode, from the next step on: a scenario's ``wind`` mapping
        (validated as in a file), a WindField or a WindSchedule, with the same stations."""
        self.sim.set_wind(wind)

    # -------------------------------------------------------------- render
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or "
                "'human' when making the environment"
            )
            return None
        frame = self._frame()
        if self.render_mode == "rgb_array":
            return frame
        if self._window is None:
            from ballooncomp.envs.render import HumanWindow

            self._window = HumanWindow(self.metadata["render_fps"])
        self._window.show(frame)
        return None

    def _frame(self) -> np.ndarray:
        if self._figure is None:
            from ballooncomp.envs.render import figure_of

            self._figure = figure_of(self.sim)
        path = np.array(self._trajectory) if self._trajectory else self.sim.world.positions[0]
        return self._figure.draw([path], winds=self.sim.world.station_winds()[0])

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None
        self._figure = None
