"""Planning with the world model: the shortest successful flight, by breadth-first search.

Every state of a search depth is stepped with every action in one batched world step, and
identical states are merged, so an exhaustive search over action sequences stays small: in the
reference scenario a few hundred states per depth instead of 2^depth sequences. Merging is
exact (bit for bit): states that differ by round-off can feel different winds.

Memory is bounded by design: at most ``max_states`` states are kept per depth. Where states
rarely coincide (an interpolated wind, a sounding), the frontier would double every step;
beyond the cap the search merges states that lie within one cell of each other (cells of
``MERGE_CELL``, doubled until the states fit), and if that is not enough keeps an evenly spread subset (in the order of their action sequences),
so it is no longer exhaustive, and says so when it finds nothing. A plan it finds is always a
real flight: each kept state carries its own exact history.

This works for tasks whose state is the world's (JDG, HWZ: stateless goals): a state of the
search is a position and a step. Success is the task's own (:meth:`ballooncomp.task.Task.success`)
for a flight that ended in the step just searched.
"""

from __future__ import annotations

import numpy as np

from ballooncomp.core.errors import UserError
from ballooncomp.envs.simulator import Simulator
from ballooncomp.scenario import Scenario, load_scenario
from ballooncomp.world import WindField, WindSchedule

#: the most states the search keeps per depth: the reference scenario needs a few hundred;
#: capped, a search of 200 steps takes about 5 s and 200 MB on this machine
MAX_STATES = 20_000
#: beyond MAX_STATES distinct states, states within one cell of this size (cube units: 10 m
#: on a 10 km site) are merged, the cells doubled until the states fit
MERGE_CELL = 1e-3


def draws_its_wind(scenario: Scenario) -> bool:
    """Whether the wind flown is not the one briefed: drawn per episode (randomised, an
    ensemble's member) or another than the ``forecast`` the pilot was given."""
    return (
        scenario.wind_randomization is not None
        or scenario.forecast is not None
        or scenario.build_wind().num_members > 1
    )


def planning_scenario(scenario: Scenario, wind: WindField | WindSchedule | None) -> Scenario:
    """The scenario to plan ``scenario`` in: itself without a guide (a plan is the whole
    flight), or to plan in ``wind`` instead of its own, also without the draws of its wind and
    without a briefing."""
    unguided = scenario if scenario.guide is None else load_scenario(scenario, guide=None)
    if wind is None:
        return unguided
    return load_scenario(
        unguided, wind_randomization=None, wind_observation="truth", forecast=None, felt_steps=0
    )


def planning_simulator(
    plain: Scenario, count: int, wind: WindField | WindSchedule | None = None
) -> Simulator:
    """``count`` environments of a :func:`planning_scenario` to plan in, in ``wind`` if given
    (a briefing, a corrected forecast, a truth)."""
    sim = Simulator(plain, count, 1)
    if wind is not None:
        sim.world.set_wind(wind)
    return sim


def require_one_wind(scenario: Scenario) -> None:
    """Planning flies one wind: refuse one drawn per episode (randomised, an ensemble)."""
    if scenario.wind_randomization is not None:
        raise UserError("planning needs a deterministic wind: remove wind_randomization")
    wind = scenario.build_wind()
    if wind.num_members > 1:
        raise UserError(
            f"planning needs one wind, but this ensemble draws one of {wind.num_members} per "
            "episode: plan on one member (a scenario with that sounding, or member: K)"
        )


def require_fixed_episode(scenario: Scenario, wind: WindField | WindSchedule | None = None) -> None:
    """Planning flies one episode: refuse a scenario whose episodes are drawn (a vertical speed,
    a launch point, a goal or anything else a task draws at a reset): two environments seeded
    apart must start alike. With ``wind``, planned in that wind, the scenario's may be drawn."""
    if wind is None:
        require_one_wind(scenario)
    if scenario.balloon.vertical_speed_range is not None:
        raise UserError(
            "planning needs one vertical speed: remove balloon.vertical_speed_range (plan each "
            "speed as its own scenario)"
        )
    sim = planning_simulator(planning_scenario(scenario, wind), 2, wind)
    sim.reset(seed=[0, 1])
    observation = sim.observe()
    values = observation.values() if isinstance(observation, dict) else [observation]
    if any(not np.array_equal(value[0], value[1]) for value in values):
        raise UserError(
            f"planning needs one episode, but scenario {scenario.name!r} draws its episodes at "
            "random (a launch area, a goal area, ...): plan a scenario with them fixed"
        )


class PlanNotFound(UserError):
    """No successful flight was found (within the search's budget, if it was capped)."""


def shortest_flight(
    scenario: Scenario,
    max_depth: int | None = None,
    max_states: int = MAX_STATES,
    *,
    wind: WindField | WindSchedule | None = None,
    start: np.ndarray | None = None,
    first_step: int = 0,
) -> list[int] | None:
    """The shortest action sequence that reaches the task's goal, or None within ``max_depth``
    steps of the episode.

    Among flights of the shortest length, the one whose action sequence comes first (as a
    number in base "number of actions") is returned, so the answer is deterministic. If the
    frontier had to be capped at ``max_states`` and nothing was found, :class:`PlanNotFound`
    says so (None would claim that no flight exists). ``wind``: plan in this wind instead of the
    scenario's; ``start`` and ``first_step``: plan the rest of a flight, from a balloon in state
    ``start`` (its position, (3,); a thermal balloon's :meth:`~ballooncomp.world.World.search_states`
    row, (6,)) after ``first_step`` steps (the task's state must be its position and step:
    :func:`~ballooncomp.pilots.scripted.searchable_by_states`).
    """
    require_fixed_episode(scenario, wind)
    scenario = planning_scenario(scenario, wind)
    actions = scenario.actions
    max_depth = scenario.max_steps if max_depth is None else min(max_depth, scenario.max_steps)
    if start is None:  # the launch's state: its position (a thermal balloon's own state too)
        launched = planning_simulator(scenario, 1, wind)
        launched.reset(seed=0)
        start = launched.world.search_states()[:, 0, 0]
    frontier = np.array(start, dtype=np.float64).reshape(-1, 1)
    capped = False
    history: list[tuple[np.ndarray, np.ndarray]] = []  # per depth: (parent index, action)
    for depth in range(first_step + 1, max_depth + 1):
        count = frontier.shape[1]
        sim = planning_simulator(scenario, count * actions, wind)
        sim.reset(seed=0)  # a deterministic scenario draws nothing: any seed will do
        sim.world.put_search_states(np.repeat(frontier, actions, axis=1)[:, :, None])
        sim.world.set_steps(depth - 1)
        choice = np.tile(np.arange(actions), count)
        outcome = sim.advance(choice[:, None])
        parent = np.repeat(np.arange(count), actions)
        reached = (outcome.terminated & sim.success())[:, 0]
        if reached.any():
            winner = int(np.flatnonzero(reached)[0])
            plan = [int(choice[winner])]
            node = int(parent[winner])
            for parents, taken in reversed(history):
                plan.append(int(taken[node]))
                node = int(parents[node])
            return plan[::-1]
        flying = np.flatnonzero(~(outcome.terminated | outcome.truncated)[:, 0])
        if len(flying) == 0:
            break
        states = sim.world.search_states()[:, flying, 0]
        _, first = np.unique(states, axis=1, return_index=True)
        cell = MERGE_CELL
        scaled = states * sim.world.search_scales[:, None]  # cube distances
        while len(first) > max_states and cell < 1.0:
            # Too many distinct states (an interpolated wind, a thermal balloon): merge those
            # in the same cell, keeping one, in cells twice as large until they fit. The kept
            # state's own flight is exact, so a plan found is a real one.
            _, first = np.unique(np.floor(scaled / cell), axis=1, return_index=True)
            cell *= 2.0
            capped = True
        first.sort()  # keep the earliest action sequence of each merged state
        if len(first) > max_states:  # bounded memory: an evenly spread subset, in order
            first = first[np.linspace(0, len(first) - 1, max_states).round().astype(np.intp)]
            capped = True
        kept = flying[first]
        # compact: a search that runs the whole episode keeps one pair of these per step
        history.append((parent[kept].astype(np.int32), choice[kept].astype(np.int8)))
        frontier = sim.world.search_states()[:, kept, 0]
    if capped:
        raise PlanNotFound(
            f"no successful flight found within {max_depth} steps, searching at most "
            f"{max_states:,} states per step (the states of this scenario rarely coincide, so "
            "the search was not exhaustive); try a faster vertical speed (a kinematic balloon), "
            "the nearest lookup, or a goal nearer the winds"
        )
    return None
