"""The batch every front end is a view of: one world and one task, E environments × N balloons.

:class:`Simulator` holds the world, the task, the observation, the action space and each
environment's seeded generator. The single environment is a view of a 1 × 1 simulator, the vector
environment of E × 1, the PettingZoo environment of 1 × N; the trainer and the rollouts
(:mod:`ballooncomp.envs.rollout`) step an E × N simulator directly. None of the views holds
physics, task logic, observation building, action checks or seeding of its own.

One step (:meth:`Simulator.advance`), in order:

0. the task hears the pilots' decisions (:meth:`ballooncomp.task.Task.decide`): a declaration,
   a launch point chosen at the first step;
1. the world moves every balloon (:meth:`ballooncomp.world.World.step`): wind read where each
   balloon is, the move, the cube check (a balloon outside it has ``left``), the step count;
2. the task judges the step (:meth:`ballooncomp.task.Task.step`): reward, and which flights it
   ``finished``;
3. finished balloons stop flying; ``terminated = left | finished``; ``truncated``: still flying
   when the scenario's ``max_steps`` ran out;
4. the reward paid, by the task's reward mode (:func:`ballooncomp.task.scoring.reward_of_results`):
   ``sparse``, the task's own; ``result``, a score of the result when a flight ends; ``rank``,
   the FAI points of each balloon within its world's field once every flight of that world has
   ended (a balloon's flight that ended earlier waits for the others, then all end together).

The scenario's ``rules`` (prohibited zones, a scoring period, altitude limits) wrap the task
(:mod:`ballooncomp.task.rules`), so every task obeys them and none needs to know them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np
from pydantic import BaseModel, ValidationError

from ballooncomp.core.errors import ConfigError, FieldProblem, explain
from ballooncomp.envs.conventions import (
    ActionSpec,
    Generators,
    env_seeds,
    generator_from,
    outcome_names,
)
from ballooncomp.envs.observation import Observer, observation_space
from ballooncomp.scenario import Scenario, WindConfig, load_scenario
from ballooncomp.task import Batch, Task, registry
from ballooncomp.task.contract import Part
from ballooncomp.task.entries import every_env
from ballooncomp.task.rules import with_rules
from ballooncomp.task.scoring import FlightScores, flight_scores, rank_rewards
from ballooncomp.world import (
    Site,
    WindField,
    WindSchedule,
    World,
    any_true,
    copy_into,
    put_rows,
)

# Read-only (1, 1) flags for the path of a batch of one.
_FLAGS = {flag: np.full((1, 1), flag) for flag in (False, True)}
for _flag in _FLAGS.values():
    _flag.flags.writeable = False


class _WindHolder(BaseModel):
    """Lets error messages name fields below ``wind``."""

    wind: WindConfig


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
    """E environments × N balloons of one scenario: world, task, observations, actions, seeds.

    ``others``: add the ``others`` entry to each balloon's observation (the other balloons of
    its world, as the PettingZoo environment's ``observe_others`` offers). ``world``: what
    builds the world flown from the same arguments (a :class:`~ballooncomp.world.World`
    subclass, or a partial of one).
    """

    def __init__(
        self,
        scenario: Scenario,
        num_envs: int = 1,
        num_balloons: int = 1,
        *,
        others: bool = False,
        world: Callable[..., World] = World,
    ) -> None:
        self.scenario = scenario
        randomization = scenario.wind_randomization
        # ``world``: the class of the world flown, the physics' by default; a recorded flight's
        # world (``ballooncomp.competition.tracks``) moves its balloons along their tracks
        self.world = world(
            scenario.build_wind(),
            num_envs,
            num_balloons,
            max_steps=scenario.max_steps,
            actions=scenario.actions,
            randomization=None
            if randomization is None
            else randomization.build(scenario.max_steps),
            descent_ratio=scenario.balloon.descent_ratio,
            felt_steps=scenario.felt_memory,
            thermal=scenario.build_thermal(),
        )
        task_class = registry.get_task(scenario.task.id)
        self.task: Task = with_rules(
            task_class(scenario.task.params, Batch(num_envs, num_balloons, scenario.max_steps)),
            scenario.rules,
            scenario.build_site(),
        )
        self.start = np.array(scenario.balloon.start, dtype=np.float64)
        self.vertical_speed = float(scenario.balloon.vertical_speed)
        self.actions = ActionSpec(self.world.num_actions, self.task.task_actions)
        #: what the observation shows of the wind: the world's, or the briefing's
        self.forecast = (
            scenario.build_forecast() if scenario.wind_observation == "forecast" else None
        )
        self.observer = Observer(self.world, self.task, others, self.forecast)
        self.flat = scenario.observation == "flat"
        #: one balloon's observation and action spaces
        self.observation_space = observation_space(self.observer.keys, self.flat)
        #: the length of one balloon's observation as a flat vector
        self.observation_size = sum(key.shape[0] for key in self.observer.keys.values())
        self.action_space = self.actions.space
        #: each environment's generator (launch areas, randomised wind, the task's draws)
        self.rngs = Generators(num_envs)
        self._seeded = False
        #: reward paid to each balloon in its current episode
        self.episode_reward = np.zeros(self.shape)
        #: the task's own reward (the sparse one) collected in the episode, which success reads
        self.task_reward = self.episode_reward if self.sparse else np.zeros(self.shape)
        #: rank mode: flights ended by the rules, waiting for the rest of their world
        self.held = np.zeros(self.shape, dtype=bool)
        self._no_task_action = (
            np.zeros(self.shape, dtype=np.intp) if self.actions.task > 1 else None
        )
        self._decides = type(self.task).decide is not Task.decide
        # The one seam of the batch of one: its step and its launch in Python scalars (held to
        # the batched ones by a test), since numpy's per-call cost is most of a single
        # balloon's step.
        self.advance = self._advance_one if self.world.one_balloon else self._advance_batch
        #: the steps of each flight the scenario's guide flies, the pilots' actions ignored
        self.guide_steps = 0 if scenario.guide is None else scenario.guide.steps
        if self.guide_steps:
            guide = scenario.guide.action_array(len(self.actions.nvec))  # type: ignore[union-attr]
            self._guide = guide[: self.guide_steps]
            self._unguided = self.advance
            self.advance = self._advance_guided
        balloon = scenario.balloon
        self._launch_one = (
            self.world.one_balloon
            and not self.world.draws_at_launch
            and balloon.launch_area is None
            and balloon.vertical_speed_range is None
        )

    @cached_property
    def site(self) -> Site | None:
        """The scenario's site (None without one): what results are measured to when ranked."""
        return self.scenario.build_site()

    @property
    def sparse(self) -> bool:
        """Whether the reward paid is the task's own (its ``sparse`` reward mode)."""
        return self.task.reward_mode == "sparse"

    @property
    def num_envs(self) -> int:
        return self.world.num_envs

    @property
    def num_balloons(self) -> int:
        return self.world.num_balloons

    @property
    def shape(self) -> tuple[int, int]:
        return (self.world.num_envs, self.world.num_balloons)

    # ------------------------------------------------------------------ seeding, resets
    def seed(
        self, seed: int | Sequence[int | None] | None, env_ids: np.ndarray | slice = slice(None)
    ) -> None:
        """New generators for ``env_ids``: environment i gets ``seed + i`` (as a single
        environment seeded so would); a sequence seeds each its own, None keeping an
        environment's generator (or, before the first seeding, giving it fresh entropy)."""
        self.rngs.reseed(env_seeds(seed, self.num_envs), np.arange(self.num_envs)[env_ids].tolist())
        self._seeded = True

    def adopt(self, env: int, rng: np.random.Generator) -> None:
        """Use ``rng`` as environment ``env``'s generator from now on (a single env's own)."""
        self.rngs.put(env, rng)
        self._seeded = True

    def reset(
        self, env_ids: np.ndarray | slice = slice(None), seed: int | Sequence | None = None
    ) -> None:
        """Launch new episodes in ``env_ids`` (indices or a slice); ``seed`` reseeds them first."""
        if seed is not None or not self._seeded:
            self.seed(seed, env_ids)
        rngs = self.rngs
        if self._launch_one and every_env(env_ids):  # the seam: nothing to draw for the one
            self.world.reset_one(self.start, self.vertical_speed)
            self.task.reset(self.world, env_ids, rngs)
            self.episode_reward[0, 0] = self.task_reward[0, 0] = 0.0
            self.held[0, 0] = False
            return
        self.world.reset(
            env_ids, self._launch_points(env_ids, rngs), self._vertical_speeds(env_ids, rngs), rngs
        )
        self.task.reset(self.world, env_ids, rngs)
        put_rows(self.episode_reward, env_ids, 0.0)
        if self.task_reward is not self.episode_reward:
            put_rows(self.task_reward, env_ids, 0.0)
        put_rows(self.held, env_ids, False)

    def episode_scenario(self, env: int) -> Scenario:
        """The scenario of the episode environment ``env`` flies, fixed as drawn at its reset
        (its first balloon's vertical speed and launch point, the task's drawn fields): one
        episode to plan, or to fly again, as a scenario of its own."""
        world = self.world
        fields: dict[str, Any] = {
            "balloon.vertical_speed": float(world.vertical_speed[env, 0]),
            "balloon.vertical_speed_range": None,
            "balloon.start": world.start_coords[:, env, 0].tolist(),
            "balloon.launch_area": None,
        }
        fields |= {f"task.{key}": value for key, value in self.task.episode_config(env).items()}
        return load_scenario(self.scenario, **fields)

    def _vertical_speeds(self, env_ids: Any, rngs: Sequence[np.random.Generator]) -> Any:
        """The scenario's vertical speed, or one drawn per balloon in its range: (k, N)."""
        span = self.scenario.balloon.vertical_speed_range
        if span is None:
            return self.vertical_speed
        envs = np.arange(self.num_envs)[env_ids]
        return np.array([rngs[env].uniform(*span, size=self.num_balloons) for env in envs])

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

    # ------------------------------------------------------------------------- stepping
    def step(self, actions: Any) -> Outcome:
        """Validate one action per balloon, (E, N) or (E, N, 2) integers, and step."""
        vertical, task_action = self.actions.split(actions, self.shape)
        return self.advance(vertical, task_action)

    def advance(self, vertical: np.ndarray, task_action: np.ndarray | None = None) -> Outcome:
        """Step with validated actions: ``vertical`` (E, N) climb-action indices and the task's
        own action (E, N), ``None`` sending 0 ("nothing") to a task that has one.

        Set per instance in ``__init__``: the batched step, or the same for a batch of one.
        """
        raise NotImplementedError  # replaced per instance

    def _advance_batch(
        self, vertical: np.ndarray, task_action: np.ndarray | None = None
    ) -> Outcome:
        if task_action is None:
            task_action = self._no_task_action
        if self._decides:
            self.task.decide(self.world, task_action)
        moved = self.world.step(vertical)
        verdict = self.task.step(self.world, moved.left, task_action)
        finished = verdict.finished
        alive = self.world.alive
        np.greater(alive, finished, out=alive)  # alive and not finished, in one operation
        truncated = np.logical_and(moved.truncated[:, None], alive)
        outcome = Outcome(verdict.reward, moved.left | finished, truncated, moved.left, finished)
        if not self.sparse:
            self.task_reward += verdict.reward
            outcome = self._pay(outcome, moved.truncated)
        self.episode_reward += outcome.reward
        return outcome

    def _pay(self, outcome: Outcome, out_of_time: np.ndarray) -> Outcome:
        """The outcome with the reward of the ``result`` or ``rank`` mode."""
        task = self.task
        if task.reward_mode == "result":
            ending = outcome.terminated | outcome.truncated
            if not any_true(ending):  # the results are read only when a flight ends
                return outcome._replace(reward=np.zeros(self.shape))
            reward = np.where(ending, task.result_reward(self.world), 0.0)
            return outcome._replace(reward=reward)
        # rank: flights ended by the rules wait until their world's last flight ends
        held = self.held
        held |= outcome.terminated
        over = out_of_time | ~self.world.alive.any(axis=1)
        reward = np.zeros(self.shape)
        if any_true(over):
            parts, penalties = task.parts(self.world), task.penalties(self.world)
            competition = task.competition_penalties(self.world)
            for env in np.flatnonzero(over):  # the field's points, as its standings give them
                reward[env] = rank_rewards(self.standings(env, parts, penalties, competition))
        terminated = held & over[:, None]
        held[over] = False
        left = terminated & self.world.left_cube
        return Outcome(reward, terminated, outcome.truncated, left, terminated & ~left)

    def _advance_one(self, vertical: np.ndarray, task_action: np.ndarray | None = None) -> Outcome:
        """:meth:`_advance_batch` for a batch of one, its bookkeeping in Python scalars."""
        if task_action is None:
            task_action = self._no_task_action
        if self._decides:
            self.task.decide(self.world, task_action)
        left, out_of_time = self.world.step_one(vertical.item())
        left_flag = _FLAGS[left]
        verdict = self.task.step(self.world, left_flag, task_action)
        done = verdict.finished.item()
        alive = self.world.alive
        if done:
            alive[0, 0] = False
        truncated = out_of_time and alive.item()
        outcome = Outcome(
            verdict.reward, _FLAGS[left or done], _FLAGS[truncated], left_flag, verdict.finished
        )
        if not self.sparse:
            self.task_reward[0, 0] += verdict.reward.item()
            outcome = self._pay(outcome, _FLAGS[out_of_time][0])
        self.episode_reward[0, 0] += outcome.reward.item()
        return outcome

    def guided(self) -> np.ndarray:
        """(E,) whether each environment's next step is flown by the scenario's guide."""
        return self.world.steps < self.guide_steps

    def guide_actions(self) -> np.ndarray:
        """(E, parts): the guide's action at each environment's next step (needs a guide)."""
        return self._guide[np.minimum(self.world.steps, self.guide_steps - 1)]

    def _advance_guided(
        self, vertical: np.ndarray, task_action: np.ndarray | None = None
    ) -> Outcome:
        """The step, the guide's actions flown where its share of the flight is not over."""
        guided = self.guided()
        if guided.any():
            plan = self.guide_actions()[:, None]  # (E, 1, parts): every balloon of a world
            where = guided[:, None]
            vertical = np.where(where, plan[..., 0], vertical)
            if plan.shape[-1] > 1:
                task_action = np.where(
                    where, plan[..., 1], 0 if task_action is None else task_action
                )
        return self._unguided(vertical, task_action)

    # -------------------------------------------------------------------------- reading
    def observe(self) -> dict[str, np.ndarray] | np.ndarray:
        """Every balloon's observation: a dict of (E, N, size) entries, or (E, N, D) if flat."""
        return self.observer.flat_batch() if self.flat else self.observer.batch()

    def observe_one(self, env: int = 0, balloon: int = 0) -> dict[str, np.ndarray] | np.ndarray:
        """One balloon's observation, fresh arrays: a dict of 1-D entries, or one vector."""
        return (
            self.observer.one_flat(env, balloon) if self.flat else self.observer.one(env, balloon)
        )

    def results(self) -> np.ndarray:
        """Each balloon's competition result now, (E, N); NaN: no result."""
        return self.task.results(self.world)

    def success(self) -> np.ndarray:
        """Whether each balloon's episode so far counts as a success, (E, N) bool."""
        return np.asarray(self.task.success(self.world, self.task_reward), dtype=bool)

    def standings(
        self,
        env: int = 0,
        parts: Sequence[Part] | None = None,
        penalties: np.ndarray | None = None,
        competition_penalties: np.ndarray | None = None,
    ) -> FlightScores:
        """The competition scores of environment ``env``'s field now: every scored part of the
        task (one, or one per task of a multi-task flight), the task and the competition
        penalties (``parts``, ``penalties``, ``competition_penalties``: the task's for the
        whole batch, when the caller has them already)."""
        task, world = self.task, self.world
        parts = task.parts(world) if parts is None else parts
        penalties = task.penalties(world) if penalties is None else penalties
        if competition_penalties is None:
            competition_penalties = task.competition_penalties(world)
        field = [replace(part, results=part.results[env]) for part in parts]
        return flight_scores(
            field, penalties[env], site=self.site, competition_penalties=competition_penalties[env]
        )

    def episode_ends(self, truncated: np.ndarray) -> dict[str, np.ndarray]:
        """What an ended episode's info reports, for every balloon (E, N): its ``result`` (NaN:
        none), its ``outcome`` (finished, left_cube, landed, time_limit) and ``is_success``.

        ``truncated`` (E, N): the flights that ran out of time (the rest ended by the rules).
        """
        return {
            "result": self.results(),
            "outcome": outcome_names(self.world.left_cube, truncated, self.world.landed),
            "is_success": self.success(),
        }

    # --------------------------------------------------------------------- resume state
    def state(self) -> tuple[dict[str, dict[str, np.ndarray]], list[dict]]:
        """The batch's state, as arrays (world, task, episode rewards) and plain data (each
        environment's generator state): :meth:`restore` puts a new simulator of the same
        scenario and shape exactly here."""
        arrays = {
            "world": self.world.state(),
            "task": self.task.state(),
            "episode": {
                "reward": self.episode_reward.copy(),
                "task_reward": self.task_reward.copy(),
                "held": self.held.copy(),
            },
        }
        return arrays, [rng.bit_generator.state for rng in self.rngs]

    def restore(self, arrays: dict[str, dict[str, np.ndarray]], rngs: list[dict]) -> None:
        """Put the simulator where :meth:`state` was taken; a ValueError says what does not fit."""
        if len(rngs) != self.num_envs:
            raise ValueError(f"{len(rngs)} generator states for {self.num_envs} environments")
        self.world.restore(arrays["world"])
        self.task.restore(arrays["task"])
        episode = arrays["episode"]
        for name, target in (
            ("reward", self.episode_reward),
            ("task_reward", self.task_reward),
            ("held", self.held),
        ):
            if name not in episode:
                raise ValueError(f"the episode's state lacks {name!r}")
            copy_into(target, episode[name], f"episode {name}")
        for env, state in enumerate(rngs):
            self.rngs.put(env, generator_from(state))
        self._seeded = True

    # ---------------------------------------------------------------------------- wind
    def set_wind(self, wind: WindField | WindSchedule | Mapping[str, Any]) -> None:
        """Replace the wind from the next step on: a field, a schedule, or a scenario's ``wind``
        mapping (validated as in a scenario file). The stations and lookup must stay the same."""
        if isinstance(wind, Mapping):
            try:
                holder = _WindHolder.model_validate({"wind": dict(wind)})
                wind = holder.wind.build(self.scenario.build_site())
            except ValidationError as error:
                raise ConfigError(explain(error, _WindHolder)) from None
            except FieldProblem as problem:
                raise ConfigError([f"wind: {message}" for _, message in problem.problems]) from None
        self.world.set_wind(wind)
