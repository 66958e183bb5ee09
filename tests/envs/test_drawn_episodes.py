"""Episodes drawn at every reset (a goal, a vertical speed), and one fixed as its own scenario."""

from __future__ import annotations

import numpy as np
import pytest

from ballooncomp.core.errors import ConfigError, UserError
from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots.planner import shortest_flight
from ballooncomp.pilots.scripted import planned_pilot
from ballooncomp.scenario import load_scenario

DRAWN = {
    "task.goal_area": {"low": [0.1, 0.5, 0.0], "high": [0.9, 0.5, 0.0]},
    "balloon.vertical_speed_range": [0.05, 0.2],
}


def drawn(**more):
    return load_scenario("paper", **DRAWN, **more)


def test_each_environment_draws_its_goal_and_each_balloon_its_speed():
    sim = Simulator(drawn(), 3, 2)
    sim.reset(seed=5)
    observation = sim.observe()
    goals, speeds = observation["goal"], observation["vertical_speed"][..., 0]
    assert goals.shape == (3, 2, 3) and np.all(goals[:, 0] == goals[:, 1])  # one per world
    assert len(np.unique(goals[:, 0, 0])) == 3
    assert np.all((goals[..., 0] >= 0.1) & (goals[..., 0] <= 0.9)) and np.all(goals[..., 1] == 0.5)
    assert np.all((speeds >= 0.05) & (speeds <= 0.2)) and len(np.unique(speeds)) == 6
    np.testing.assert_allclose(speeds, sim.world.vertical_speed)
    # A new launch draws anew, only where asked; the same seeds draw the same again.
    sim.reset(np.array([1]))
    again = sim.observe()
    assert np.all(again["goal"][[0, 2]] == goals[[0, 2]]) and np.any(again["goal"][1] != goals[1])
    other = Simulator(drawn(), 3, 2)
    other.reset(seed=5)
    np.testing.assert_array_equal(other.observe()["goal"], goals)


def test_the_drawn_goal_is_the_one_reached():
    scenario = drawn()
    sim = Simulator(scenario, 1, 1)
    sim.reset(seed=3)
    fixed = sim.episode_scenario(0)
    goal = np.array(fixed.task.params.goal)
    np.testing.assert_array_equal(goal, sim.task.goal[:, 0, 0])
    np.testing.assert_allclose(sim.observe()["goal"][0, 0], goal, rtol=1e-6)
    plan = shortest_flight(fixed)
    assert plan is not None
    # The plan of the fixed scenario lands the drawn episode too, on the drawn goal.
    for step, action in enumerate(plan):
        outcome = sim.step(np.array([[action]]))
        if step < len(plan) - 1:
            assert not outcome.terminated.any()
    assert outcome.terminated[0, 0] and sim.success()[0, 0]
    assert np.linalg.norm(sim.world.positions[0, 0] - goal) < 0.03


def test_a_fixed_episode_is_an_ordinary_scenario():
    sim = Simulator(drawn(), 2, 1)
    sim.reset(seed=8)
    fixed = sim.episode_scenario(1)
    assert fixed.balloon.vertical_speed_range is None and fixed.task.params.goal_area is None
    assert fixed.balloon.vertical_speed == pytest.approx(sim.world.vertical_speed[1, 0])
    assert list(fixed.task.params.goal) == sim.task.goal[:, 1, 0].tolist()
    # Nothing drawn: the fixed scenario of a fixed scenario is itself.
    plain = Simulator(load_scenario("paper"), 1, 1)
    plain.reset(seed=0)
    assert plain.episode_scenario(0).to_dict() == load_scenario("paper").to_dict()


def test_a_resumed_simulator_keeps_its_drawn_goals():
    sim = Simulator(drawn(), 4, 1)
    sim.reset(seed=2)
    arrays, rngs = sim.state()
    other = Simulator(drawn(), 4, 1)
    other.reset(seed=99)
    other.restore(arrays, rngs)
    np.testing.assert_array_equal(other.task.goal, sim.task.goal)


def test_the_planner_refuses_episodes_drawn_at_random():
    with pytest.raises(UserError, match="balloon.vertical_speed_range"):
        planned_pilot(drawn())
    goal_only = load_scenario("paper", **{"task.goal_area": DRAWN["task.goal_area"]})
    with pytest.raises(UserError, match="draws its episodes at random"):
        shortest_flight(goal_only)


def test_a_speed_range_must_be_ordered_and_in_range():
    with pytest.raises(ConfigError, match="vertical_speed_range: low 0.2 exceeds high 0.1"):
        load_scenario("paper", **{"balloon.vertical_speed_range": [0.2, 0.1]})
    with pytest.raises(ConfigError, match="vertical_speed_range"):
        load_scenario("paper", **{"balloon.vertical_speed_range": [0.0, 0.1]})


def test_a_multi_task_flight_fixes_its_tasks_draws():
    area = DRAWN["task.goal_area"]
    scenario = load_scenario(
        "paper", task={"id": "sequence", "tasks": [{"id": "jdg", "goal_area": area}, {"id": "xdt"}]}
    )
    sim = Simulator(scenario, 2, 1)
    sim.reset(seed=4)
    fixed = sim.episode_scenario(1)
    jdg = fixed.task.params.tasks[0]
    assert jdg["goal_area"] is None and jdg["goal"] == sim.task.tasks[0].goal[:, 1, 0].tolist()
    assert fixed.task.params.tasks[1] == {"id": "xdt"}
