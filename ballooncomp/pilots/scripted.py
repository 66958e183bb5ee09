"""Pilots that follow a script: random actions, simple vertical patterns, or a planned flight.

The baselines a competition field or a benchmark compares against:

* ``random``: uniformly random actions over the whole action space (the task's part too);
* ``hover``: stays near its launch altitude (up and down in turn; "hold" with 3 actions);
* ``climb-then-descend``: climbs for a sixteenth of the episode, descends as long, then hovers;
* ``planner``: the best flight planning finds (:func:`planned_pilot`).

``hover`` and ``climb-then-descend`` drop a marker (task action 1, for a task that has one) at
each quarter of the episode, and declare nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ballooncomp.core.errors import UserError
from ballooncomp.envs.rollout import View
from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots.planner import (
    MAX_STATES,
    PlanNotFound,
    draws_its_wind,
    require_fixed_episode,
    shortest_flight,
)
from ballooncomp.pilots.search import search_flight
from ballooncomp.scenario import Scenario, load_scenario
from ballooncomp.task.marks import DROP
from ballooncomp.world import WindField, WindSchedule


def _nvec(scenario: Scenario) -> tuple[int, ...]:
    """The scenario's action space as (vertical, task) choices, task omitted when it has none."""
    return Simulator(scenario, 1, 1).actions.nvec


class RandomPilot:
    """Uniformly random actions over the whole action space (the task's part included)."""

    def __init__(self, nvec: Sequence[int]) -> None:
        self.nvec = np.array(nvec)

    @classmethod
    def of(cls, scenario: Scenario) -> RandomPilot:
        return cls(_nvec(scenario))

    def act(self, view: View, rng: np.random.Generator) -> np.ndarray:
        if len(self.nvec) == 1:
            return rng.integers(self.nvec[0], size=len(view.steps))
        return rng.integers(self.nvec, size=(len(view.steps), len(self.nvec)))


class PatternPilot:
    """A vertical pattern by step, ``vertical(steps) -> actions``; markers at each quarter."""

    def __init__(
        self, scenario: Scenario, vertical: Callable[[np.ndarray, int], np.ndarray]
    ) -> None:
        self.nvec = _nvec(scenario)
        self.vertical = vertical
        self.actions = scenario.actions
        quarter = max(1, scenario.max_steps // 4)
        self.drops = np.array([quarter, 2 * quarter, 3 * quarter]) - 1

    def act(self, view: View, rng: np.random.Generator) -> np.ndarray:
        vertical = self.vertical(view.steps, self.actions)
        if len(self.nvec) == 1:
            return vertical
        task = np.where(np.isin(view.steps, self.drops), DROP, 0)
        return np.stack([vertical, task], axis=-1)


def _hover(steps: np.ndarray, actions: int) -> np.ndarray:
    if actions == 3:
        return np.ones_like(steps)  # hold
    return (steps % 2 == 0).astype(np.int64)  # up, down, up, ...


def hover_pilot(scenario: Scenario) -> PatternPilot:
    """Stays near the launch altitude."""
    return PatternPilot(scenario, _hover)


def climb_then_descend_pilot(scenario: Scenario) -> PatternPilot:
    """Climbs for a sixteenth of the episode, descends as long, then hovers."""
    leg = max(1, scenario.max_steps // 16)

    def vertical(steps: np.ndarray, actions: int) -> np.ndarray:
        up = actions - 1
        return np.where(steps < leg, up, np.where(steps < 2 * leg, 0, _hover(steps, actions)))

    return PatternPilot(scenario, vertical)


class PlanPilot:
    """Flies a fixed sequence of actions, (T,) vertical or (T, 2) with the task's part; once it
    is over, descends and does nothing else."""

    def __init__(self, plan: Sequence[int] | np.ndarray) -> None:
        plan = np.asarray(plan, dtype=np.int64)
        after = np.zeros((1, *plan.shape[1:]), dtype=np.int64)  # descend, nothing
        self.plan = np.concatenate([plan.reshape(-1, *plan.shape[1:]), after])
        #: the number of planned steps
        self.steps = len(plan)

    def act(self, view: View, rng: np.random.Generator) -> np.ndarray:
        return self.plan[np.minimum(view.steps, len(self.plan) - 1)]


def searchable_by_states(scenario: Scenario) -> bool:
    """Whether breadth-first search over positions is exact here: the task has no action of
    its own and no state a flight carries that a verdict reads (its verdicts depend on where
    and when only; a best track point changes results only)."""
    task = Simulator(scenario, 1, 1).task
    return task.task_actions == 1 and not task.verdict_state()


def planned_wind(scenario: Scenario) -> WindField | WindSchedule | None:
    """The wind a flight of ``scenario`` is planned in: the briefing where the wind flown is
    drawn per episode or is not the briefing, else None (its own)."""
    return scenario.build_forecast().wind if draws_its_wind(scenario) else None


def planned_pilot(scenario: Scenario) -> PlanPilot:
    """A pilot flying a planned flight: the shortest successful one by exhaustive search
    (:mod:`ballooncomp.pilots.planner`) where the task allows it, else the best one the
    cross-entropy search finds (:mod:`ballooncomp.pilots.search`), successful or not. Where the
    wind flown is drawn per episode or is not the briefing, it is planned on the briefing
    (:meth:`~ballooncomp.scenario.Scenario.build_forecast`) and flown open loop: the pilot who
    never looks out; where nothing succeeds in the briefing, it flies the best attempt the
    cross-entropy search finds (it is flown in another wind, which may be kinder)."""
    wind = planned_wind(scenario)
    if scenario.balloon.launch_area is not None:  # where nothing succeeds: the best attempt
        require_fixed_episode(a_launch(scenario), wind)  # refused now, not at the first flight
        return EachLaunchPilot(
            lambda point: PlanPilot(
                plan_in(launch_scenario(scenario, point), wind, best_attempt=True)
            )
        )
    if wind is None:
        return PlanPilot(plan_in(scenario))
    return PlanPilot(plan_in(scenario, wind, best_attempt=True))


def guide_flight(scenario: Scenario) -> np.ndarray:
    """The flight a reverse curriculum starts along (``curriculum.schedule: along_plan``): the
    planner's, or where the wind flown is drawn, the planner's on the briefing (the best
    attempt where nothing succeeds there). A UserError where there is none to start along."""
    if scenario.balloon.launch_area is not None:
        raise UserError("a guide is one flight, from one launch point: remove balloon.launch_area")
    wind = planned_wind(scenario)
    return plan_in(scenario, wind, best_attempt=wind is not None)


def launch_scenario(scenario: Scenario, point: Sequence[float] | np.ndarray) -> Scenario:
    """``scenario`` launched from ``point`` only (its units): one launch of its launch area, as
    a scenario the planners plan."""
    fields = {"balloon.start": [float(x) for x in point], "balloon.launch_area": None}
    return load_scenario(scenario, **fields)


def a_launch(scenario: Scenario) -> Scenario:
    """``scenario`` launched from one point of its launch area (its low corner), or itself: what
    the planners check that one launch fixes the rest of an episode in."""
    area = scenario.balloon.launch_area
    return scenario if area is None else launch_scenario(scenario, area.low)


def launch_point(view: View, row: int) -> np.ndarray:
    """Where row ``row``'s balloon launched (the scenario's units), (3,)."""
    return view.world.start_coords[:, int(view.envs[row]), int(view.balloons[row])]


class EachLaunchPilot:
    """Over a launch area: each balloon flies the plan ``plan_for(point)`` makes for the point it
    launched at (made when its episode starts; one per point)."""

    def __init__(self, plan_for: Callable[[np.ndarray], PlanPilot]) -> None:
        self.plan_for = plan_for
        self._known: dict[bytes, PlanPilot] = {}
        self._rows: dict[int, PlanPilot] = {}  # row → its episode's plan

    def act(self, view: View, rng: np.random.Generator) -> np.ndarray:
        for row in np.flatnonzero(view.starts):
            point = launch_point(view, row)
            key = point.tobytes()
            if key not in self._known:
                self._known[key] = self.plan_for(point.copy())
            self._rows[int(row)] = self._known[key]
        return np.stack(
            [
                self._rows[row].plan[min(int(step), self._rows[row].steps)]
                for row, step in enumerate(view.steps)
            ]
        )


def plan_in(
    scenario: Scenario,
    wind: WindField | WindSchedule | None = None,
    *,
    start: np.ndarray | None = None,
    first_step: int = 0,
    max_states: int = MAX_STATES,
    best_attempt: bool = False,
) -> np.ndarray:
    """The planner's flight in ``scenario`` (in ``wind`` instead of its own, if given), from its
    launch or from ``start`` after ``first_step`` steps; a UserError when none succeeds, or
    with ``best_attempt`` (from the launch) the best flight the cross-entropy search finds.
    ``max_states``: the breadth-first search's cap per step."""
    if scenario.balloon.launch_area is not None:
        raise UserError("the planner needs one launch point: remove balloon.launch_area")
    require_fixed_episode(scenario, wind)
    if not searchable_by_states(scenario):
        if first_step:
            raise UserError(
                f"task {scenario.task.id!r} carries a flight state its verdicts read, so a "
                "flight cannot be planned again from a position: use the planner or the oracle"
            )
        return search_flight(scenario, wind=wind).actions
    try:
        plan = shortest_flight(
            scenario, wind=wind, start=start, first_step=first_step, max_states=max_states
        )
    except PlanNotFound:
        if not (best_attempt and first_step == 0):
            raise
        plan = None
    if plan is None and best_attempt and first_step == 0:
        return search_flight(scenario, wind=wind).actions
    if plan is None:
        where = "" if wind is None else " in the wind planned on"
        raise UserError(
            f"no flight succeeds within {scenario.max_steps} steps{where} in scenario "
            f"{scenario.name!r}; try --pilot random or a faster vertical speed"
        )
    return np.array(plan, dtype=np.int64)
