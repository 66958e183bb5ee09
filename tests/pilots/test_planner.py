"""The shortest successful flights of docs/paper.md §1, found by searching action sequences."""

from __future__ import annotations

import itertools

import gymnasium
import numpy as np
import pytest

import ballooncomp
from ballooncomp.pilots.planner import shortest_flight


def shortest_by_enumeration(vertical_speed: float, longest: int) -> int | None:
    """Try every action sequence of each length in one vector env (one env per sequence)."""
    for length in range(1, longest + 1):
        sequences = np.array(list(itertools.product([0, 1], repeat=length)))
        envs = ballooncomp.make_vec(
            "paper",
            num_envs=len(sequences),
            vertical_speed=vertical_speed,
            autoreset_mode="disabled",
        )
        envs.reset(seed=0)
        flying = np.ones(len(sequences), dtype=bool)
        for step in range(length):
            _, reward, terminated, truncated, _ = envs.step(sequences[:, step])
            if ((reward > 0) & flying).any():
                return length
            flying &= ~(terminated | truncated)
            if not flying.any():
                break
            # Ended envs must not be stepped with autoreset disabled: park them on a reset.
            if (~flying).any():
                envs.reset(options={"reset_mask": ~flying & (terminated | truncated)})
    return None


@pytest.mark.parametrize(("vertical_speed", "steps"), [(0.25, 6), (0.125, 8)])
def test_search_agrees_with_enumerating_every_sequence(vertical_speed, steps):
    assert shortest_by_enumeration(vertical_speed, steps) == steps
    plan = shortest_flight(ballooncomp.load_scenario("paper", vertical_speed=vertical_speed))
    assert len(plan) == steps


@pytest.mark.parametrize(("vertical_speed", "steps"), [(0.25, 6), (0.025, 27)])
def test_shortest_flights_of_the_reference_scenario(vertical_speed, steps):
    plan = shortest_flight(ballooncomp.load_scenario("paper", vertical_speed=vertical_speed))
    assert len(plan) == steps
    # No shorter flight exists: the search is exhaustive up to its depth.
    assert (
        shortest_flight(
            ballooncomp.load_scenario("paper", vertical_speed=vertical_speed), steps - 1
        )
        is None
    )
    # Replayed through gymnasium.make, the plan reaches the goal on its last step.
    env = gymnasium.make("ballooncomp/JDG-v0", vertical_speed=vertical_speed)
    env.reset(seed=0)
    rewards = [env.step(action)[1] for action in plan]
    assert rewards == [0.0] * (steps - 1) + [1.0]


def test_the_final_task_flight_follows_the_papers_pattern():
    plan = shortest_flight(ballooncomp.load_scenario("paper"))
    env = ballooncomp.make("paper")
    _, info = env.reset(seed=0)
    path = [info["position"]]
    for action in plan:
        path.append(env.step(action)[4]["position"])
    path = np.array(path)
    assert path[:, 2].max() > 0.25  # climbed into the upper (east) wind
    assert path[:, 0].min() < 0.4  # drifted left past the goal
    assert path[-1, 0] > path[:, 0].min()  # and came back with the bottom (west) wind


def test_planning_refuses_randomised_wind():
    data = ballooncomp.scenario.builtin.builtin("paper")
    data["wind_randomization"] = {"rotation_deg": 5}
    with pytest.raises(ValueError, match="deterministic wind"):
        shortest_flight(ballooncomp.load_scenario(data))
