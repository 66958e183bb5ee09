"""Pilots that follow a script: uniformly random actions, or a fixed plan of actions."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ballooncomp.core.errors import UserError
from ballooncomp.envs.rollout import View
from ballooncomp.pilots.planner import shortest_flight
from ballooncomp.scenario import Scenario
from ballooncomp.task import registry


class RandomPilot:
    """Uniformly random actions over the whole action space (the task's part included)."""

    def __init__(self, nvec: Sequence[int]) -> None:
        self.nvec = np.array(nvec)

    @classmethod
    def of(cls, scenario: Scenario) -> RandomPilot:
        return cls([scenario.actions, *_task_part(scenario)])

    def act(self, view: View, rng: np.random.Generator) -> np.ndarray:
        if len(self.nvec) == 1:
            return rng.integers(self.nvec[0], size=len(view.steps))
        return rng.integers(self.nvec, size=(len(view.steps), len(self.nvec)))


def _task_part(scenario: Scenario) -> list[int]:
    task_actions = registry.get_task(scenario.task.id).task_actions
    return [task_actions] if task_actions > 1 else []


class PlanPilot:
    """Flies a fixed sequence of vertical actions, one per step; descends once it is over."""

    def __init__(self, plan: Sequence[int]) -> None:
        self.plan = np.array([*plan, 0], dtype=np.int64)  # 0 (descend) after the plan

    def act(self, view: View, rng: np.random.Generator) -> np.ndarray:
        return self.plan[np.minimum(view.steps, len(self.plan) - 1)]


def planned_pilot(scenario: Scenario) -> PlanPilot:
    """A pilot flying the shortest successful flight (see :mod:`ballooncomp.pilots.planner`)."""
    task = registry.get_task(scenario.task.id)
    if task.task_actions > 1:
        raise UserError(
            f"the planner flies up/down only, and task {scenario.task.id!r} needs its own action "
            "too; use --pilot random"
        )
    if scenario.balloon.launch_area is not None:
        raise UserError("the planner needs one launch point: remove balloon.launch_area")
    plan = shortest_flight(scenario)
    if plan is None:
        raise UserError(
            f"no flight reaches the goal within {scenario.max_steps} steps in scenario "
            f"{scenario.name!r}; try --pilot random or a faster vertical speed"
        )
    return PlanPilot(plan)


#: scripted pilots by name, as ``fly --pilot`` and competitions name them
PILOTS = {"planner": planned_pilot, "random": RandomPilot.of}


def make_pilot(name: str, scenario: Scenario) -> PlanPilot | RandomPilot:
    """The scripted pilot called ``name`` for ``scenario``; a UserError naming the choices."""
    if name not in PILOTS:
        raise UserError(f"unknown pilot {name!r}; use one of {', '.join(PILOTS)}")
    return PILOTS[name](scenario)
