"""The single-balloon Gymnasium environment: a view of a 1 × 1 simulator."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import EnvSpec
from gymnasium.error import ResetNeeded

from ballooncomp.envs.actions import action_view
from ballooncomp.envs.conventions import EPISODE_INFO, check_seed, episode_info, outcome_name
from ballooncomp.envs.simulator import Outcome, Simulator
from ballooncomp.envs.tracks import Tracks
from ballooncomp.scenario import Scenario, load_scenario


class BalloonEnv(gym.Env):
    """Fly one hot-air balloon through a wind field to win a competition task.

    ## Description
    A balloon flies in the unit cube (z is altitude, z = 0 the ground). It cannot steer: the wind
    of the nearest station (by default) carries it horizontally, and the only control is up or
    down. Finding the altitude whose wind blows where you want to go is the whole game, as in
    real ballooning. The task (a plug-in, see ``ballooncomp tasks``) decides goals, reward, the
    end of the flight and success; the reference is Judge Declared Goal from the paper.

    ## Action Space
    ``Discrete(2)``: 0 descend, 1 ascend, each by ``vertical_speed`` (``actions: 3`` in the
    scenario adds "hold": 0 descend, 1 hold, 2 ascend). A task with an action of its own (e.g.
    drop a marker) makes it ``MultiDiscrete([vertical, task])``; ``action="discrete"`` shows it as
    one ``Discrete(vertical * task)`` index, in C order (:mod:`ballooncomp.envs.actions`).

    ## Observation Space
    A ``Dict`` of 1-D float32 Boxes (see :mod:`ballooncomp.envs.observation`), or with
    ``observation="flat"`` one ``Box`` of them concatenated in this order:

    | entry             | size | min | max | meaning                                  |
    |-------------------|------|-----|-----|------------------------------------------|
    | position          | 3    | -1  | 2   | balloon (x, y, z)                        |
    | goal (JDG)        | 3    | 0   | 1   | the task's entries come here             |
    | station_positions | 3 S  | 0   | 1   | wind stations (x, y, z), one after another|
    | station_winds     | 2 S  | -1  | 1   | their wind (u, v) per step: flown or, in |
    |                   |      |     |     | forecast mode, briefed                   |
    | vertical_speed    | 1    | 0   | 1   | climb/sink per step                      |
    | felt_wind         | 3 k  | -1  | 2   | ``felt_steps`` k > 0: (u, v, z) felt in  |
    |                   |      |     |     | each of the last k steps, newest first   |

    67 floats on the reference scenario, the paper's observation. ``info`` has the same keys,
    types and shapes from ``reset`` on (docs/api.md#infos): ``position`` (the exact float64
    position), ``step``, and ``is_success``, ``result``, ``has_result`` and ``outcome`` (a code
    of :data:`~ballooncomp.envs.conventions.OUTCOME_CODES`), which hold False, 0.0, False and 0
    until the episode ends.

    ## Rewards
    The task's. JDG: +1 on reaching the goal (3-D distance < radius), 0 otherwise.

    ## Starting State
    The scenario's ``balloon.start``, (0.5, 0.5, 0) on the ground for the reference.

    ## Episode End
    Termination: the balloon leaves the cube (any coordinate outside [0, 1] by more than 1e-9,
    checked before the goal), or the task finishes the flight (goal reached; for XDT its own
    time limit). Truncation: the scenario's ``max_steps`` (200 for the reference), which is
    also ``env.spec.max_episode_steps``; ``gymnasium.make(id, max_steps=K)`` changes it (the
    scenario is checked with it). ``gymnasium.make(id, max_episode_steps=K)`` adds Gymnasium's
    ``TimeLimit(K)``, as for any environment, which ends episodes at K when K is shorter (an
    environment cannot see its wrappers, so a longer K does not lengthen them: the scenario's
    end comes first, as the Arcade Learning Environment's own frame limit does);
    ``ballooncomp.make(id, max_episode_steps=K)`` sets the scenario's ``max_steps`` to K.

    ## Arguments
    ``BalloonEnv(scenario="paper", render_mode=None, action="multidiscrete", **overrides)``:
    ``scenario`` is a built-in name, a YAML/TOML/JSON path, a mapping or a
    :class:`~ballooncomp.scenario.Scenario`; ``action`` the action view (``"discrete"``: one
    index, see above);
    ``overrides`` set scenario fields by dotted path or alias, e.g. ``vertical_speed=0.25``,
    ``observation="flat"`` or ``**{"task.radius": 0.05}``. An unknown keyword is a
    ``TypeError`` (also a :class:`~ballooncomp.core.errors.ConfigError`).

    ## Version History
    * v0: the paper's environment, with time limits as truncation and a 1e-9 bounds tolerance.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: str | Path | dict | Scenario = "paper",
        render_mode: str | None = None,
        action: str = "multidiscrete",
        **overrides: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not supported; use one of "
                f"{self.metadata['render_modes']} or None"
            )
        self.render_mode = render_mode
        self._spec: EnvSpec | None = None
        self._action_view = action
        self._build(load_scenario(scenario, **overrides))
        self._ended: bool | None = None  # None: never reset
        self._figure = None
        self._window = None

    def _build(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.sim = Simulator(scenario)
        self.observation_space = self.sim.observation_space
        self._actions = action_view(self.sim.actions, self._action_view)
        self.action_space = self._actions.space
        self._vertical = np.zeros((1, 1), dtype=np.intp)
        self._task_action = np.zeros((1, 1), dtype=np.intp) if self.sim.actions.task > 1 else None
        self._tracks = Tracks(self.sim.world) if self.render_mode else None

    # ------------------------------------------------------------- the episode length
    @property
    def spec(self) -> EnvSpec | None:
        return self._spec

    @spec.setter
    def spec(self, spec: EnvSpec | None) -> None:
        # gymnasium.make sets a spec without an episode length: the scenario's is the one.
        if spec is not None and spec.max_episode_steps is None:
            spec = copy.copy(spec)
            spec.max_episode_steps = self.scenario.max_steps
        self._spec = spec

    # --------------------------------------------------------------------------- API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        seed = check_seed(seed)
        super().reset(seed=seed)
        self.sim.adopt(0, self.np_random)  # the env's own generator, as Gymnasium has it
        self.sim.reset()
        self._ended = False
        if self._tracks is not None:
            self._tracks.launch(slice(None))
        if self.render_mode == "human":
            self.render()
        return self.sim.observe_one(), self._info(None)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        if self._ended is not False:
            raise ResetNeeded(
                "step() called before reset(): call env.reset(seed=...) first"
                if self._ended is None
                else "the episode has ended (terminated or truncated): call env.reset() "
                "before stepping again"
            )
        vertical, task = self._actions.one(action)
        self._vertical[0, 0] = vertical
        if self._task_action is not None:
            self._task_action[0, 0] = task
        outcome = self.sim.advance(self._vertical, self._task_action)
        terminated, truncated = bool(outcome.terminated[0, 0]), bool(outcome.truncated[0, 0])
        self._ended = terminated or truncated
        if self._tracks is not None:
            self._tracks.step(outcome.terminated | outcome.truncated, self._vertical)
            if self.render_mode == "human":
                self.render()
        info = self._info(outcome if self._ended else None)
        return self.sim.observe_one(), float(outcome.reward[0, 0]), terminated, truncated, info

    def _info(self, ended: Outcome | None) -> dict[str, Any]:
        """The float64 position and the step; success, result and outcome once it has ended."""
        world = self.sim.world
        info: dict[str, Any] = {
            "position": world.coords[:, 0, 0].copy(),
            "step": world.steps.item(),
            **EPISODE_INFO,
        }
        if ended is not None:  # what Simulator.episode_ends says, for the one balloon
            info |= episode_info(
                self.sim.success()[0, 0],
                self.sim.results()[0, 0],
                outcome_name(world.left_cube[0, 0], ended.truncated[0, 0], world.landed[0, 0]),
            )
        return info

    def set_wind(self, wind: Any) -> None:
        """Replace the wind mid-episode, from the next step on: a scenario's ``wind`` mapping
        (validated as in a file), a WindField or a WindSchedule, with the same stations."""
        self.sim.set_wind(wind)

    # ------------------------------------------------------------------------ render
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or "
                "'human' when making the environment"
            )
            return None
        from ballooncomp.envs.render import present

        return present(self, self._frame())

    def _frame(self) -> np.ndarray:
        from ballooncomp.envs.render import figure_of

        if self._figure is None:
            self._figure = figure_of(self.sim)
        path = self._tracks.path(0, 0) if self._ended is not None else self.sim.world.positions[0]
        return self._figure.draw([path], winds=self.sim.world.station_winds()[0])

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None
        self._figure = None
