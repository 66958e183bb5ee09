"""Flying a scenario with a given policy, and drawing the flight: what `ballooncomp fly` does."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ballooncomp.config import Scenario
from ballooncomp.envs.single import BalloonEnv
from ballooncomp.planning import shortest_flight

Policy = Callable[[dict[str, np.ndarray], int], int]


@dataclass
class Flight:
    """One flown episode: positions (T + 1, 3), the actions taken, and how it ended."""

    scenario: Scenario
    positions: np.ndarray
    actions: list[int]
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
        actions.append(int(action))
        total += reward
        if terminated or truncated:
            break
    return Flight(scenario, np.array(positions), actions, total, info["outcome"], info["result"])


def planned_policy(scenario: Scenario) -> tuple[Policy, list[int]]:
    """A policy that flies the shortest successful flight (see :mod:`ballooncomp.planning`)."""
    plan = shortest_flight(scenario)
    if plan is None:
        raise ValueError(
            f"no flight reaches the goal within {scenario.max_steps} steps in scenario "
            f"{scenario.name!r}; try --policy random or a faster vertical speed"
        )
    return (lambda _observation, step: plan[step]), plan


def random_policy(scenario: Scenario, seed: int) -> Policy:
    rng = np.random.default_rng(seed)
    return lambda _observation, _step: int(rng.integers(scenario.actions))


def draw_flights(
    flights: Sequence[Flight], path: str | Path, labels: Sequence[str] | None = None
) -> Path:
    """The paper's three-panel figure of one or more flights of the same scenario, as PNG."""
    from ballooncomp.envs.render import FlightFigure
    from ballooncomp.simulator import Simulator

    scenario = flights[0].scenario
    sim = Simulator(scenario)
    task = sim.task
    figure = FlightFigure(
        sim.world.wind.stations,
        sim.world.station_winds()[0],
        task.goal_points(),
        getattr(task.config, "radius", None),
        title=f"{scenario.name}: {task.name}",
        dpi=110,
    )
    figure.draw([flight.positions for flight in flights], labels)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.save(str(path))
    return path
