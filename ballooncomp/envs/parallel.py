"""The multi-balloon PettingZoo environment: N pilots fly one task in one wind and are ranked."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from ballooncomp.envs.observation import POSITION_BOUNDS, Observer, balloon_space
from ballooncomp.envs.simulator import Simulator
from ballooncomp.envs.single import InvalidActionError, action_space, describe_actions
from ballooncomp.scenario import Scenario, load_scenario
from ballooncomp.task.scoring import Scores, score


class BalloonParallelEnv(ParallelEnv):
    """Several balloons, one task, one wind: a balloon competition as a PettingZoo ParallelEnv.

    Agents ``balloon_0 … balloon_{N-1}`` each fly a balloon of one shared world. Each observes
    its own state and the task's keys, as in :class:`~ballooncomp.envs.single.BalloonEnv`; with
    ``observe_others=True`` also ``others`` (N − 1, 4): the other balloons' positions and whether
    they still fly, in agent order — watching other balloons is how pilots read the wind at
    altitudes they are not flying.

    Rewards: each agent's own from the task (``reward="task"``); or, with ``reward="rank"``, the
    competition's normalised points (winner 1, see :mod:`ballooncomp.task.scoring`) at the end of the
    episode, 0 before. An agent whose balloon lands, reaches its goal or leaves the cube leaves
    ``agents`` (with ``reward="rank"`` it stays, frozen, until the episode ends, to receive its
    points). The episode ends when every balloon is done, or at ``max_steps`` (truncation).

    An agent that leaves early finds its ``result`` (None: no result) in the info of its last
    step. When the episode ends, every agent still in ``agents`` finds ``result``, ``rank``,
    ``points`` and ``ranking`` (the whole field's, early leavers included) in its info; the same
    ranking stays in :attr:`final_ranking` until the next reset.
    """

    metadata = {"render_modes": ["rgb_array"], "name": "ballooncomp_parallel_v0", "render_fps": 10}

    def __init__(
        self,
        scenario: str | Path | dict | Scenario = "paper",
        num_balloons: int = 8,
        observe_others: bool = False,
        reward: Literal["task", "rank"] = "task",
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        if int(num_balloons) < 1:
            raise ValueError(f"num_balloons must be at least 1, got {num_balloons}")
        if reward not in ("task", "rank"):
            raise ValueError(f"reward must be 'task' or 'rank', got {reward!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(
                f"render_mode {render_mode!r} is not supported; use 'rgb_array' or None"
            )
        self.scenario = load_scenario(scenario, **overrides)
        self.num_balloons = int(num_balloons)
        self.sim = Simulator(self.scenario, 1, self.num_balloons)
        self.observer = Observer(self.sim)
        self.observe_others = observe_others
        self.reward_mode = reward
        self.render_mode = render_mode
        self.possible_agents = [f"balloon_{i}" for i in range(self.num_balloons)]
        self.agents: list[str] = []
        self._index = {agent: i for i, agent in enumerate(self.possible_agents)}
        space = balloon_space(self.sim)
        if observe_others:
            others = spaces.Box(*POSITION_BOUNDS, (self.num_balloons - 1, 4), dtype=np.float32)
            space = spaces.Dict([*space.spaces.items(), ("others", others)])
        self._observation_space = space
        self._action_space = action_space(self.sim)
        self._rng: np.random.Generator | None = None
        self._vertical = np.zeros((1, self.num_balloons), dtype=np.intp)
        self._task_action = (
            np.zeros((1, self.num_balloons), dtype=np.intp) if self.sim.task_actions > 1 else None
        )
        self._done = np.zeros(self.num_balloons, dtype=bool)
        self._indexed_agents: list[str] | None = None
        self._agent_indices: list[int] = []
        self._agent_array = np.zeros(0, dtype=np.intp)
        self._others: np.ndarray | None = None
        self._templates: list[dict[str, np.ndarray | None]] = []  # per balloon, constant views
        self._constant_ids: dict[str, int] = {}
        self._paths: list[list[np.ndarray]] = []
        self._figure = None
        #: the whole field's ranking once the episode has ended (None before)
        self.final_ranking: dict[str, dict[str, Any]] | None = None

    # The same space objects every call, as PettingZoo expects.
    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_space

    # ------------------------------------------------------------------ API
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, dict[str, Any]]]:
        if seed is not None or self._rng is None:
            self._rng, _ = seeding.np_random(seed)
        self.sim.reset(slice(None), [self._rng])
        self.agents = list(self.possible_agents)
        self._done[:] = False
        self.final_ranking = None
        self._paths = (
            [[p] for p in self.sim.world.coords[:, 0].T.copy()] if self.render_mode else []
        )
        return self._observations_and_infos(self.agents)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("the episode has ended: call reset() before stepping again")
        self._set_actions(actions)
        reward, terminated, truncated, _, _ = self.sim.step(self._vertical, self._task_action)
        reward, terminated, truncated = reward[0], terminated[0], truncated[0]
        self._indices(self.agents)
        acting = self._agent_array  # numpy indexing by an array, not by a list it must convert
        self._done |= terminated
        over = bool(self._done.all() or truncated[acting].any())
        if self.reward_mode == "rank":
            # Everyone waits for the end: then the normalised points are the only reward.
            reward = self.scores().normalised() if over else np.zeros(self.num_balloons)
            terminated = np.full(self.num_balloons, over) & ~truncated
        agents = self.agents
        indices = acting
        ending, cut = terminated[indices], truncated[indices]
        rewards = dict(zip(agents, reward[indices].tolist(), strict=True))
        terminations = dict(zip(agents, ending.tolist(), strict=True))
        truncations = dict(zip(agents, (cut | (over & ~ending)).tolist(), strict=True))
        observations, infos = self._observations_and_infos(agents)
        if over:
            self.final_ranking = ranking = self.ranking()
            for agent in agents:
                infos[agent].update(ranking[agent], ranking=ranking)
        elif ending.any():
            # Leaving now, they will not see the final infos: their result is settled, so say it.
            results = self.sim.task.results(self.sim.world)[0]
            for position in np.flatnonzero(ending).tolist():
                infos[agents[position]]["result"] = _result(results[indices[position]])
        if self.render_mode:
            for number, path in enumerate(self._paths):
                path.append(self.sim.world.coords[:, 0, number].copy())
        gone = ending | cut | over
        if gone.any():
            self.agents = [a for a, done in zip(agents, gone.tolist(), strict=True) if not done]
        return observations, rewards, terminations, truncations, infos

    def _set_actions(self, actions: dict[str, Any]) -> None:
        try:
            # No cast to int here: a float action would be truncated instead of reported.
            chosen = np.asarray([actions[agent] for agent in self.agents])
        except KeyError as error:
            raise InvalidActionError(
                f"no action for {error.args[0]!r}; give one per agent in env.agents"
            ) from None
        except (ValueError, TypeError):
            chosen = np.array([], dtype=float)  # ragged or not integers: reported below
        shape = (len(self.agents), 2) if self._task_action is not None else (len(self.agents),)
        limits = np.array([self.sim.world.num_actions, self.sim.task_actions])[: len(shape[1:]) + 1]
        if (
            chosen.shape != shape
            or chosen.dtype.kind not in "iu"
            or (chosen < 0).any()
            or (chosen >= limits).any()
        ):
            raise InvalidActionError(
                f"actions must be one per agent in env.agents, each in {self._action_space}: "
                f"{describe_actions(self.sim)}"
            )
        self._indices(self.agents)
        indices = self._agent_array
        if self._task_action is None:
            self._vertical[0, indices] = chosen
        else:
            self._vertical[0, indices], self._task_action[0, indices] = chosen[:, 0], chosen[:, 1]

    def _observations_and_infos(
        self, agents: list[str]
    ) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, dict[str, Any]]]:
        """Per agent, its observation and info.

        Observations are views: into this step's fresh batch arrays (the position), and into the
        read-only constant ones (stations, static winds, fixed goals, the vertical speed), whose
        per-agent dicts are kept between steps and copied. One loop over the agents builds both;
        it is what the environment's speed at large N comes down to.
        """
        batch = self.observer.batch()
        constant = {name: value for name, value in batch.items() if not value.flags.writeable}
        if not self._templates:  # every key in the space's order; fresh ones filled per step
            names = [*batch, *(["others"] if self.observe_others else [])]
            self._templates = [dict.fromkeys(names) for _ in range(self.num_balloons)]
        for name, value in constant.items():
            if self._constant_ids.get(name) != id(value):  # new values (a launch, a new wind)
                for template, view in zip(self._templates, value[0], strict=True):
                    template[name] = view
                self._constant_ids[name] = id(value)
        # Kept alive, so that no other array can take their ids while they are compared with.
        self._constant_arrays = constant
        self._constant_ids = {name: self._constant_ids[name] for name in constant}
        # Only the live agents' rows: after most balloons have landed, a step costs what the
        # few still flying need.
        indices = self._indices(agents)
        live = self._agent_array
        fresh = [(name, value[0][live]) for name, value in batch.items() if value.flags.writeable]
        world = self.sim.world
        if self.observe_others:
            others = np.concatenate([world.coords[:, 0].T, world.alive[0][:, None]], axis=1)
            fresh.append(("others", others.astype(np.float32)[self._others_index()[live]]))
        positions = list(world.coords[:, 0][:, live].T.copy())  # float64, for the infos
        step = int(world.steps[0])
        templates = self._templates
        observations, infos = {}, {}
        # Rows become views in C (list of an array); the loop only puts them together.
        if len(fresh) == 1:  # the common case: only the position is new
            name, rows = fresh[0][0], list(fresh[0][1])
            for agent, index, row, position in zip(agents, indices, rows, positions, strict=True):
                values = templates[index].copy()
                values[name] = row
                observations[agent] = values
                infos[agent] = {"position": position, "step": step}
        else:
            names = [name for name, _ in fresh]
            per_agent = zip(*(list(column) for _, column in fresh), strict=True)
            for agent, index, rows, position in zip(
                agents, indices, per_agent, positions, strict=True
            ):
                values = templates[index].copy()
                values.update(zip(names, rows, strict=True))
                observations[agent] = values
                infos[agent] = {"position": position, "step": step}
        return observations, infos

    def _others_index(self) -> np.ndarray:
        """(N, N − 1): row i lists every balloon but i, in order (made once, when first asked)."""
        if self._others is None:
            n = self.num_balloons
            columns = np.arange(n - 1)[None, :]
            self._others = columns + (columns >= np.arange(n)[:, None])
        return self._others

    def _indices(self, agents: list[str]) -> list[int]:
        """Balloon indices of ``agents`` (cached: the list changes only when agents leave)."""
        if agents is not self._indexed_agents:
            self._indexed_agents = agents
            self._agent_indices = [self._index[agent] for agent in agents]
            self._agent_array = np.array(self._agent_indices, dtype=np.intp)
        return self._agent_indices

    # --------------------------------------------------------------- scoring
    def scores(self) -> Scores:
        """Ranks and competition points of the whole field, from the task's results now."""
        results = self.sim.task.results(self.sim.world)[0]
        return score(results, type(self.sim.task).better)

    def ranking(self) -> dict[str, dict[str, Any]]:
        """Per agent: result (None: no result), rank (0: none) and points."""
        results = self.sim.task.results(self.sim.world)[0]
        scores = self.scores()
        return {
            agent: {
                "result": _result(results[i]),
                "rank": int(scores.rank[i]),
                "points": int(scores.points[i]),
            }
            for i, agent in enumerate(self.possible_agents)
        }

    # ---------------------------------------------------------------- render
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        from ballooncomp.envs.render import figure_of

        if self._figure is None:
            self._figure = figure_of(self.sim)
        labels = list(self.possible_agents) if self.num_balloons <= 10 else None
        return self._figure.draw(
            [np.array(p) for p in self._paths], labels, winds=self.sim.world.station_winds()[0]
        )

    def close(self) -> None:
        self._figure = None


def _result(value: float) -> float | None:
    return None if np.isnan(value) else float(value)
