"""Pilots for a wind that is not the one briefed: the oracle, who knows the truth, and the pilot
who replans on the forecast corrected by the wind it felt (model predictive control).

Beside them, the ``planner`` (:func:`~ballooncomp.pilots.scripted.planned_pilot`) plans once on
the briefing and flies it open loop. All three plan an episode whose task is fixed; only the
wind may be drawn (randomised, an ensemble's member, another wind than the briefing), and over a
launch area each balloon's flight is planned from the point it launched at.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ballooncomp.core.errors import UserError
from ballooncomp.envs.rollout import View
from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots.planner import require_fixed_episode
from ballooncomp.pilots.scripted import (
    a_launch,
    launch_point,
    launch_scenario,
    plan_in,
    searchable_by_states,
)
from ballooncomp.scenario import Scenario
from ballooncomp.world import WindField, WindSchedule

#: the MPC pilot's default: plan again every this many steps (when it felt something new)
REPLAN_EVERY = 10
#: the oracle's and the MPC pilot's breadth-first searches keep at most this many states per
#: step (the planner's keeps ten times as many): they plan many times, and a search that finds
#: nothing runs to the episode's end, at a cost that grows with the states kept
REPLAN_MAX_STATES = 2_000
#: a felt wind this far from the corrected briefing's (cube units per step) is news
NEWS = 1e-9


class OraclePilot:
    """Plans each episode on the wind it really flies (read from the world, as drawn at the
    launch) and flies that plan (where nothing succeeds, the best attempt the cross-entropy
    search finds): the ceiling the other pilots are measured against."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        #: over a launch area, each balloon's flight is planned from where it launched
        self.each_launch = scenario.balloon.launch_area is not None
        # refused now, not at the first flight: an episode that draws more than its wind
        require_fixed_episode(a_launch(scenario), scenario.build_forecast().wind)
        self._nothing = no_plan(scenario)
        self._plans: dict[int, np.ndarray] = {}  # row → the plan of its episode
        self._known: dict[bytes, np.ndarray] = {}  # a wind's tables (and launch) → its plan

    def _plan(self, wind: WindField | WindSchedule, point: np.ndarray) -> np.ndarray:
        key = (wind.tables if isinstance(wind, WindSchedule) else wind.table).tobytes()
        if self.each_launch:
            key += point.tobytes()
        if key not in self._known:
            scenario = launch_scenario(self.scenario, point) if self.each_launch else self.scenario
            self._known[key] = plan_in(
                scenario, wind, max_states=REPLAN_MAX_STATES, best_attempt=True
            )
        return self._known[key]

    def act(self, view: View, rng: np.random.Generator) -> np.ndarray:
        for row in np.flatnonzero(view.starts):
            wind = view.world.episode_wind(int(view.envs[row]))
            self._plans[int(row)] = self._plan(wind, launch_point(view, row))
        plans = [self._plans[row] for row in range(len(view.steps))]
        return np.stack(
            [_planned(plan, int(step)) for plan, step in zip(plans, view.steps, strict=True)]
        )


@dataclass
class _Flight:
    """What the MPC pilot knows of one balloon's flight."""

    correction: np.ndarray  # (S,) complex: felt minus briefed, where it flew
    plan: np.ndarray  # the actions planned, from the step planned_at on
    scenario: Scenario  # what it plans: the scenario, launched where this balloon launched
    planned_at: int = 0
    tried_at: int = 0  # the last step it planned (or tried to)
    news: bool = False  # it felt a wind the corrected briefing did not predict since then
    previous: np.ndarray | None = None  # where the balloon was at the last step


class MPCPilot:
    """Plans on the briefing, then again from where the balloon is, on the briefing corrected by
    the wind it felt, at most every ``every`` steps and only when it felt a wind the corrected
    briefing did not predict: at the stations around each point it flew through, the briefed
    wind is shifted so that it equals the wind felt there (the latest measurement wins). The
    correction holds at every step of a briefing that changes with time. Where no flight
    succeeds in the corrected wind, it keeps its plan.

    It replans by the breadth-first search from the balloon's state (its position; a thermal
    balloon's speed, envelope temperature and fuel too), so the task's flight state must be
    the balloon's and the step (:func:`~ballooncomp.pilots.scripted.searchable_by_states`)."""

    def __init__(self, scenario: Scenario, every: int = REPLAN_EVERY) -> None:
        if every < 1:
            raise UserError(
                f"the MPC pilot replans at most every `every` steps: give at least 1, got {every}"
            )
        if not searchable_by_states(scenario):
            raise UserError(
                f"the MPC pilot replans from the balloon's position, but task {scenario.task.id!r} "
                "carries a flight state its verdicts read: use the planner or the oracle"
            )
        self.scenario, self.every = scenario, int(every)
        #: over a launch area, each balloon's flight is planned from where it launched
        self.each_launch = scenario.balloon.launch_area is not None
        self.forecast = scenario.build_forecast()
        require_fixed_episode(a_launch(scenario), self.forecast.wind)
        self._nothing = no_plan(scenario)
        self._flights: dict[int, _Flight] = {}
        #: each launch's first plan (the briefing's): one launch point, or one per point
        self._launch_plans: dict[bytes, np.ndarray] = {}

    def _launched(self, point: Sequence[float] | np.ndarray) -> Scenario:
        """The scenario planned for a balloon launched at ``point``."""
        return launch_scenario(self.scenario, point) if self.each_launch else self.scenario

    def _learn(self, flight: _Flight, position: np.ndarray, step: int) -> None:
        """Correct the briefing by the wind felt in the step from ``flight.previous``."""
        before = flight.previous.reshape(3, 1)
        felt = complex(position[0] - before[0, 0], position[1] - before[1, 0])
        index, weight = self.forecast.geometry.lookup(before)
        if weight is None:  # the nearest station's wind: (1,)
            stations, shares = index, np.ones(1)
        else:  # a blend of stations, (K, 1): those with a share
            used = weight[:, 0] > 0
            stations, shares = index[used, 0], weight[used, 0]
        briefed = self.forecast.tables(np.array([step - 1]))[0] + flight.correction
        error = felt - np.sum(briefed[stations] * shares)
        flight.correction[stations] += error
        flight.news |= abs(error) > NEWS

    def act(self, view: View, rng: np.random.Generator) -> np.ndarray:
        actions = []
        for row in range(len(view.steps)):
            step, position = int(view.steps[row]), view.positions[row]
            flight = self._flights.get(row)
            if step == 0 or flight is None:
                stations = self.forecast.geometry.num_stations
                correction = np.zeros(stations, dtype=np.complex128)
                launched = self._launched(launch_point(view, row))
                flight = self._flights[row] = _Flight(correction, self._nothing, launched)
            elif view.flying[row] and flight.previous is not None:
                self._learn(flight, position, step)
            due = flight.news and step - flight.tried_at >= self.every
            if view.flying[row] and (step == 0 or due):
                env, balloon = int(view.envs[row]), int(view.balloons[row])
                self._replan(flight, view.world.search_states()[:, env, balloon], step)
            flight.previous = position.copy()
            actions.append(_planned(flight.plan, step - flight.planned_at))
        return np.stack(actions)

    def _replan(self, flight: _Flight, state: np.ndarray, step: int) -> None:
        """Plan again from the balloon's ``state`` (its position; a thermal balloon's own too)."""
        flight.tried_at, flight.news = step, False
        launch = flight.scenario.balloon.start
        key = np.asarray(launch, dtype=np.float64).tobytes()
        if step == 0 and key in self._launch_plans:  # nothing felt yet: the same plan
            flight.plan, flight.planned_at = self._launch_plans[key], 0
            return
        wind = self.forecast.corrected(flight.correction)
        try:
            plan = plan_in(
                flight.scenario,
                wind,
                start=state,
                first_step=step,
                max_states=REPLAN_MAX_STATES,
                best_attempt=True,  # at the launch: the best attempt, where nothing succeeds
            )
        except UserError:  # nothing succeeds from here in the corrected wind: keep the plan
            return
        flight.plan, flight.planned_at = plan, step
        if step == 0:
            self._launch_plans[key] = plan


def no_plan(scenario: Scenario) -> np.ndarray:
    """An empty plan of the scenario's action shape: (0,), or (0, 2) with a task action."""
    return np.zeros((0, *(() if Simulator(scenario).actions.task == 1 else (2,))), np.int64)


def _planned(plan: np.ndarray, index: int) -> np.ndarray:
    """The plan's action at ``index``, or, after its end, descend (and no task action)."""
    if index < len(plan):
        return plan[index]
    return np.zeros(plan.shape[1:], dtype=np.int64)
