"""Flying a scenario with a given policy, and drawing the flight: what `ballooncomp fly` does."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ballooncomp.core.errors import UserError
from ballooncomp.envs.single import BalloonEnv
from ballooncomp.pilots.planner import shortest_flight
from ballooncomp.scenario import Scenario
from ballooncomp.task import registry

Policy = Callable[[dict[str, np.ndarray], int], int]


@dataclass
class Flight:
    """One flown episode: positions (T + 1, 3), the actions taken, and how it ended."""

    scenario: Scenario
    positions: np.ndarray
    actions: list
    total_reward: float
    outcome: str
    result: float | None  # the task's competition result; None: no result
    labels: dict[str, str] = field(default_factory=dict)

    @property
    def steps(self) -> int:
        return len(self.actions)


def fly(scenario: Scenario, policy: Policy, seed: int = 0) -> Flight:
    """Fly one episode of ``scenario``; ``policy(observation, step)`` returns the action."""
    env = BalloonEnv(scenario)
    observation, info = env.reset(seed=seed)
    positions, actions, total = [info["position"]], [], 0.0
    while True:
        action = policy(observation, len(actions))
        observation, reward, terminated, truncated, info = env.step(action)
        positions.append(info["position"])
        actions.append(action)
        total += reward
        if terminated or truncated:
            break
    return Flight(scenario, np.array(positions), actions, total, info["outcome"], info["result"])


def planned_policy(scenario: Scenario) -> tuple[Policy, list[int]]:
    """A policy that flies the shortest successful flight (see :mod:`ballooncomp.pilots.planner`)."""
    task = registry.get_task(scenario.task.id)
    if task.task_actions > 1:
        raise UserError(
            f"the planner flies up/down only, and task {scenario.task.id!r} needs its own action "
            "too; use --policy random"
        )
    plan = shortest_flight(scenario)
    if plan is None:
        raise UserError(
            f"no flight reaches the goal within {scenario.max_steps} steps in scenario "
            f"{scenario.name!r}; try --policy random or a faster vertical speed"
        )
    return (lambda _observation, step: plan[step]), plan


def random_policy(scenario: Scenario, seed: int) -> Policy:
    """Uniformly random actions, the task's own action included when it has one."""
    rng = np.random.default_rng(seed)
    task_actions = registry.get_task(scenario.task.id).task_actions
    if task_actions == 1:
        return lambda _observation, _step: int(rng.integers(scenario.actions))
    return lambda _observation, _step: np.array(
        [rng.integers(scenario.actions), rng.integers(task_actions)]
    )


def draw_flights(
    flights: Sequence[Flight], path: str | Path, labels: Sequence[str] | None = None
) -> Path:
    """The paper's three-panel figure of one or more flights of the same scenario, as PNG."""
    from ballooncomp.envs.render import figure_of
    from ballooncomp.envs.simulator import Simulator

    scenario = flights[0].scenario
    sim = Simulator(scenario)
    figure = figure_of(sim, dpi=110)
    figure.draw([flight.positions for flight in flights], labels)
    path = figure_path(path)
    figure.save(str(path))
    return path


def figure_path(path: str | Path) -> Path:
    """Where a figure will be written: ``.png`` added when there is no suffix; checked first,
    so that a bad path fails before any work is done."""
    path = Path(path)
    if not path.suffix and not path.is_dir():
        path = path.with_suffix(".png")
    if path.is_dir():
        raise UserError(
            f"--out {path} is a directory; give a file name such as {path / 'flight.png'}"
        )
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise UserError(f"cannot write {path}: {error.strerror} ({error.filename})") from None
    return path
