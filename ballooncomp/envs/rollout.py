"""Flying pilots through a batch: the one rollout loop, and the record of a flight.

A *pilot* chooses actions for the balloons it flies from what it is shown (:class:`View`): the
observations, and the exact positions and step counts that scripted pilots and the planner read.
:class:`Rollout` flies one or several pilots through a :class:`~ballooncomp.envs.simulator.
Simulator` of E environments × N balloons, step by step: act, step, record, and start a world
again once every flight in it has ended (or its time ran out). Evaluation, figures, ``fly``,
competitions, the conformance checks and the trainer's collection are all loops over
:meth:`Rollout.step`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from ballooncomp.envs.conventions import result_value
from ballooncomp.envs.simulator import Outcome, Simulator
from ballooncomp.envs.tracks import Tracks
from ballooncomp.scenario import Scenario
from ballooncomp.world import World, copy_into


@dataclass(frozen=True)
class View:
    """What a pilot is shown of the B balloons it flies (rows in environment-major order)."""

    #: the observations as one float32 vector each, (B, D), in the documented order
    flat: np.ndarray
    #: exact positions, (B, 3) float64
    positions: np.ndarray
    #: steps taken in each balloon's episode, (B,)
    steps: np.ndarray
    #: the environment each row flies in, (B,)
    envs: np.ndarray
    #: the balloon of its environment each row is, (B,)
    balloons: np.ndarray
    #: whether each row's balloon still flies, (B,) (an ended flight waits for its world)
    flying: np.ndarray
    #: the world flown, for pilots that know more than a pilot can (the oracle reads the
    #: episode's true wind from it): a learned policy reads ``flat`` only
    world: World

    @property
    def starts(self) -> np.ndarray:
        """(B,) the rows whose episode starts at this step (their first observation)."""
        return self.steps == 0


class Pilot(Protocol):
    """Anything that chooses one action per balloon: (B,) or (B, 2) integers.

    A pilot may keep state from step to step (a recurrent policy's memory): a rollout shows it
    the same rows in the same order at every step, and a row's state ends where
    ``view.starts`` says its next episode begins."""

    def act(self, view: View, rng: np.random.Generator) -> np.ndarray: ...


@dataclass
class Flight:
    """One balloon's episode: where it went, what it did, how it ended and what it scored."""

    env: int
    balloon: int
    positions: np.ndarray  # (T + 1, 3), the launch point first; empty when not recorded
    actions: np.ndarray  # (T,) or (T, 2); empty when not recorded
    steps: int
    reward: float  # the episode's total reward
    outcome: str  # finished, left_cube, landed or time_limit
    result: float | None  # the task's competition result; None: no result
    success: bool


class Fleet(NamedTuple):
    """The balloons a pilot is flown among in each world: ``balloons`` together, each
    observing the others (the observation's ``others`` entries) or not. An agent trained
    with ``observe_others`` reads the others of its training worlds, so it is flown in worlds
    like them."""

    balloons: int = 1
    others: bool = False

    def simulator(self, scenario: Scenario, envs: int) -> Simulator:
        """``envs`` environments of ``scenario``, each flying this fleet."""
        return Simulator(scenario, envs, self.balloons, others=self.others)


#: one balloon alone in its world
ALONE = Fleet()


@dataclass(frozen=True)
class RolloutStep:
    """What one step of a rollout did: per slot (E · N, environment-major) arrays."""

    observation: np.ndarray  # (E·N, D) what the pilots saw
    actions: np.ndarray  # (E·N,) or (E·N, 2)
    outcome: Outcome  # of the simulator, each (E, N)
    next_observation: np.ndarray  # (E·N, D) after the step, before any world started again
    next_positions: np.ndarray  # (E·N, 3) where the balloons were then
    active: np.ndarray  # (E·N,) the slot was flying at the step's start: a real transition
    guided: np.ndarray  # (E·N,) of those, flown by the scenario's guide: not the pilot's
    flights: list[Flight]  # the flights that ended in this step


class Rollout:
    """Fly ``pilots`` through ``sim``, episode after episode.

    ``pilots``: one pilot for every balloon, or one per balloon of a world (index n flies
    balloon n of every environment). ``seed`` seeds the environments (environment i with
    seed + i); ``rng`` is the pilots' generator (default: one from ``seed``). ``record``: keep
    positions and actions for the :class:`Flight` records. ``restart``: start a world again
    when its flights have ended; without, an ended world stays as it is.
    """

    def __init__(
        self,
        sim: Simulator,
        pilots: Pilot | Sequence[Pilot],
        *,
        seed: int | None = None,
        rng: np.random.Generator | None = None,
        record: bool = True,
        restart: bool = True,
    ) -> None:
        self.sim = sim
        count = sim.num_balloons
        self.pilots = list(pilots) if isinstance(pilots, Sequence) else [pilots] * count
        if len(self.pilots) != count:
            raise ValueError(
                f"{len(self.pilots)} pilots for {count} balloons; give one per balloon"
            )
        # Balloon columns grouped by pilot: each pilot is asked once per step for all of its.
        groups: dict[int, list[int]] = {}
        for column, pilot in enumerate(self.pilots):
            groups.setdefault(id(pilot), []).append(column)
        self._groups = [(self.pilots[columns[0]], np.array(columns)) for columns in groups.values()]
        self.rng = (
            rng if rng is not None else np.random.default_rng([0 if seed is None else seed, 1])
        )
        self.restart = restart
        self.tracks = Tracks(sim.world) if record else None
        sim.reset(seed=seed)
        #: flights in progress, (E, N): False once a flight ended (until its world starts again)
        self.flying = np.ones(sim.shape, dtype=bool)
        #: steps of each flight so far, (E, N)
        self.length = np.zeros(sim.shape, dtype=np.int64)
        if self.tracks is not None:
            self.tracks.launch(slice(None))
        self.observation = self._flat()

    def _flat(self) -> np.ndarray:
        observation = self.sim.observe()
        if isinstance(observation, dict):
            observation = np.concatenate(list(observation.values()), axis=-1, dtype=np.float32)
        return observation.reshape(-1, observation.shape[-1])

    def _actions(self) -> np.ndarray:
        """Every balloon's action, (E, N) or (E, N, 2), each pilot asked for its balloons."""
        sim = self.sim
        positions = sim.world.positions
        steps = np.broadcast_to(sim.world.steps[:, None], sim.shape)
        envs = np.broadcast_to(np.arange(sim.num_envs)[:, None], sim.shape)
        balloons = np.broadcast_to(np.arange(sim.num_balloons), sim.shape)
        flat = self.observation.reshape(*sim.shape, -1)
        actions = np.zeros((*sim.shape, *((2,) if sim.actions.task > 1 else ())), dtype=np.int64)
        for pilot, columns in self._groups:
            view = View(
                flat[:, columns].reshape(-1, flat.shape[-1]),
                positions[:, columns].reshape(-1, 3),
                steps[:, columns].reshape(-1),
                envs[:, columns].reshape(-1),
                balloons[:, columns].reshape(-1),
                (self.flying[:, columns] & sim.world.alive[:, columns]).reshape(-1),
                sim.world,
            )
            chosen = np.asarray(pilot.act(view, self.rng))
            actions[:, columns] = chosen.reshape(sim.num_envs, len(columns), *actions.shape[2:])
        return actions

    def step(self) -> RolloutStep:
        """One step of every flying balloon; worlds whose flights all ended start again."""
        sim = self.sim
        observation, actions = self.observation, self._actions()
        active = self.flying.copy()
        guided = np.zeros(sim.shape, dtype=bool)
        if sim.guide_steps:  # what is flown there is the guide's: record it
            guided[:] = sim.guided()[:, None]
            guided &= active
            plan = sim.guide_actions()[:, None]  # (E, 1, parts)
            actions[guided] = np.broadcast_to(
                plan[..., 0] if actions.ndim == 2 else plan, actions.shape
            )[guided]
        outcome = sim.step(actions)
        ended = (outcome.terminated | outcome.truncated) & active
        self.length += active
        if self.tracks is not None:
            self.tracks.step(ended, actions)
        self.flying &= ~ended
        next_observation = self._flat()
        next_positions = sim.world.positions.reshape(-1, 3).copy()
        flights = self._flights(ended, outcome.truncated) if ended.any() else []
        # A world starts again when none of its balloons flies (its time running out ends all).
        over = ~self.flying.any(axis=1)
        if self.restart and over.any():
            envs = np.flatnonzero(over)
            sim.reset(envs)
            self.flying[envs] = True
            self.length[envs] = 0
            if self.tracks is not None:
                self.tracks.launch(envs)
            self.observation = self._flat()
        else:
            self.observation = next_observation
        return RolloutStep(
            observation,
            actions.reshape(-1, *actions.shape[2:]),
            outcome,
            next_observation,
            next_positions,
            active.reshape(-1),
            guided.reshape(-1),
            flights,
        )

    def _flights(self, ended: np.ndarray, truncated: np.ndarray) -> list[Flight]:
        ends = self.sim.episode_ends(truncated)
        flights = []
        for env, balloon in zip(*np.nonzero(ended), strict=True):
            env, balloon = int(env), int(balloon)
            recorded = self.tracks is not None
            flights.append(
                Flight(
                    env,
                    balloon,
                    self.tracks.path(env, balloon) if recorded else np.zeros((0, 3)),
                    self.tracks.actions(env, balloon) if recorded else np.zeros(0, np.int64),
                    int(self.length[env, balloon]),
                    float(self.sim.episode_reward[env, balloon]),
                    str(ends["outcome"][env, balloon]),
                    result_value(ends["result"][env, balloon]),
                    bool(ends["is_success"][env, balloon]),
                )
            )
        return flights

    def state(self) -> tuple[dict[str, dict[str, np.ndarray]], list[dict]]:
        """The rollout's state (its flights in progress and its simulator's), as arrays and
        plain data; flights are not recorded across it (a resumed rollout records anew)."""
        arrays, rngs = self.sim.state()
        arrays["rollout"] = {"flying": self.flying.copy(), "length": self.length.copy()}
        return arrays, rngs

    def restore(self, arrays: dict[str, dict[str, np.ndarray]], rngs: list[dict]) -> None:
        """Put the rollout where :meth:`state` was taken; a ValueError says what does not fit."""
        self.sim.restore(arrays, rngs)
        copy_into(self.flying, arrays["rollout"]["flying"], "flying")
        copy_into(self.length, arrays["rollout"]["length"], "length")
        if self.tracks is not None:
            self.tracks = Tracks(self.sim.world)
            self.tracks.launch(slice(None))
        self.observation = self._flat()

    def run_each(self) -> list[Flight]:
        """Without restarts: every balloon's one flight, by environment, then balloon."""
        flights = self.run(self.sim.num_envs * self.sim.num_balloons)
        return sorted(flights, key=lambda flight: (flight.env, flight.balloon))

    def run(self, episodes: int) -> list[Flight]:
        """Fly until ``episodes`` flights have ended (or, without restarts, every flight has);
        the flights in the order they ended (ties: environment, then balloon)."""
        flights: list[Flight] = []
        while len(flights) < episodes and self.flying.any():
            flights += self.step().flights
        return flights[:episodes]
