"""The task mixture: one task drawn per episode, its rules alone, and its episode fixed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ballooncomp
from ballooncomp.core.errors import ConfigError
from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots.planner import shortest_flight

UP, DOWN = 1, 0
# The reference mixture: JDG (goal 0.4), HWZ (goals 0.4 and 0.3), XDT (100 steps).
TASKS = ["Judge Declared Goal", "Hesitation Waltz", "Maximum Distance Time"]


def mixture(chosen: int | None = None, envs: int = 1) -> Simulator:
    overrides = {} if chosen is None else {"task.chosen": chosen}
    sim = Simulator(ballooncomp.load_scenario("task:mixture", **overrides), envs, 1)
    sim.reset(seed=0)
    return sim


def hover(steps: int) -> list[int]:
    return [UP if i % 2 == 0 else DOWN for i in range(steps)]


def fly(sim: Simulator, actions: list[int]) -> list:
    return [sim.step(np.full(sim.shape, action)) for action in actions]


def test_each_environment_draws_a_task_and_sees_which():
    sim = mixture(envs=60)
    chosen = sim.task.chosen.copy()
    assert set(chosen) == {0, 1, 2}  # uniform over 60 draws: each at least once
    one_hot = sim.observe()["task_id"][:, 0]
    np.testing.assert_array_equal(one_hot.argmax(axis=1), chosen)
    assert np.all(one_hot.sum(axis=1) == 1)
    sim.reset(np.array([0]))  # a new episode in environment 0 only
    assert np.all(sim.task.chosen[1:] == chosen[1:])


def test_the_drawn_task_alone_is_scored():
    # The paper's flight to (0.4, 0.5): HWZ's nearer goal, and JDG's goal too, but JDG was not
    # drawn and has no result.
    sim = mixture(chosen=1)
    plan = shortest_flight(ballooncomp.load_scenario("paper"))
    outcomes = fly(sim, plan)
    assert not any(o.terminated[0, 0] for o in outcomes[:-1])
    assert outcomes[-1].terminated[0, 0] and sim.success()[0, 0]
    parts = sim.task.parts(sim.world)
    assert [p.name for p in parts] == [f"{n}. {name}" for n, name in enumerate(TASKS, 1)]
    assert math.isnan(parts[0].results[0, 0]) and math.isnan(parts[2].results[0, 0])
    assert parts[1].results[0, 0] < 0.03
    # always flying HWZ, the mixture scores as HWZ: its result, not "has one"
    assert sim.results()[0, 0] == parts[1].results[0, 0]


def test_a_drawn_task_counts_as_a_result_and_a_chosen_one_as_its_own():
    sim = mixture(envs=60)
    plan = shortest_flight(ballooncomp.load_scenario("paper"))
    fly(sim, plan)
    results = sim.results()[:, 0]
    assert set(results[np.isfinite(results)]) == {1.0}  # drawn: 1 where the drawn task has one
    assert sim.task.better == "larger"
    xdt = ballooncomp.load_scenario("task:xdt")
    alone = mixture(chosen=2).task
    assert (alone.better, alone.scale) == ("larger", Simulator(xdt, 1, 1).task.scale)
    assert (alone.result_unit, mixture(chosen=0).task.better) == ("distance", "smaller")


def test_hovering_reaches_no_goal_of_the_drawn_hwz():
    sim = mixture(chosen=1)
    fly(sim, hover(60))  # east along the ground, out of the cube: both goals lie west
    assert not sim.success()[0, 0]


def test_xdt_drawn_ends_at_its_time_limit_with_its_distance():
    tasks = [{"id": "jdg"}, {"id": "xdt", "time_limit": 30}]
    scenario = ballooncomp.load_scenario("task:mixture", **{"task.tasks": tasks, "task.chosen": 1})
    sim = Simulator(scenario, 1, 1)
    sim.reset(seed=0)
    outcomes = fly(sim, hover(30))  # 30 steps east along the ground: 0.3 from the launch
    assert outcomes[-1].terminated[0, 0] and not any(o.terminated[0, 0] for o in outcomes[:-1])
    assert sim.success()[0, 0]  # lasted the limit in the cube
    assert sim.task.parts(sim.world)[1].results[0, 0] == pytest.approx(0.3)


def test_a_drawn_episode_fixes_as_its_own_task_and_plans():
    sim = mixture(envs=6)
    for env in range(6):
        fixed = sim.episode_scenario(env)
        assert fixed.task.params.chosen == sim.task.chosen[env]
        plan = shortest_flight(fixed)
        assert plan is not None
        again = Simulator(fixed, 1, 1)
        again.reset(seed=env)
        for action in plan:
            outcome = again.step(np.array([[action]]))
        assert outcome.terminated[0, 0] and again.success()[0, 0]


def test_a_chosen_index_must_exist():
    with pytest.raises(ConfigError, match="task.chosen: 3 is not a task index"):
        ballooncomp.load_scenario("task:mixture", **{"task.chosen": 3})


def test_every_task_of_the_catalogue_mixes_in_one_mixture_and_no_more_than_32():
    from ballooncomp.task import registry

    def reference(task_id: str) -> dict:  # the task fields of its reference scenario
        params = ballooncomp.load_scenario(f"task:{task_id}").task.params
        return {"id": task_id, **params.model_dump(exclude_none=True)}

    mixable = [reference(t) for t in registry.task_ids() if t not in ("mixture", "sequence")]
    assert len(mixable) > 16  # more than a mixture held before
    sim = Simulator(ballooncomp.load_scenario("task:mixture", **{"task.tasks": mixable}), 4, 1)
    sim.reset(seed=0)
    assert sim.observe()["task_id"].shape == (4, 1, len(mixable))
    with pytest.raises(ConfigError, match="task.tasks: takes at most 32"):
        ballooncomp.load_scenario("task:mixture", **{"task.tasks": [{"id": "jdg"}] * 33})


def test_a_mixture_of_tasks_that_draw_fixes_every_tasks_draws():
    # JDG draws its goal even in episodes that fly HWZ (its entries are in the observation):
    # a fixed episode fixes them all, so the planner can fly each, and a held-out report tells
    # the tasks apart.
    from pathlib import Path

    from ballooncomp.train.held_out import held_out_episodes

    path = Path(__file__).parents[2] / "examples" / "scenarios" / "multi_task.yaml"
    scenario = ballooncomp.load_scenario(path)
    episodes = held_out_episodes(scenario, count=9, seed=1000)
    labels = {episode.label for episode in episodes}
    assert labels == {"Judge Declared Goal", "Hesitation Waltz", "Maximum Distance Time"}
    for episode in episodes:
        jdg = episode.scenario.task.params.tasks[0]
        assert jdg["goal_area"] is None and len(jdg["goal"]) == 3


def test_the_result_reward_pays_the_drawn_tasks_result_reward():
    from ballooncomp.task.scoring import result_rewards

    tasks = [
        {"id": "jdg"},
        {"id": "hwz", "goals": [[0.4, 0.5, 0.0]]},
        {"id": "xdt", "time_limit": 30},
    ]
    scenario = ballooncomp.load_scenario(
        "task:mixture", **{"task.reward": "result", "task.tasks": tasks}
    )
    sim = Simulator(scenario, 30, 1)
    sim.reset(seed=0)
    chosen = sim.task.chosen.copy()
    assert set(chosen) == {0, 1, 2}
    # JDG and HWZ fly the paper's flight to (0.4, 0.5); XDT hovers east for its 30 steps
    plan = shortest_flight(ballooncomp.load_scenario("paper"))
    steps = max(len(plan), 30)  # the landed balloons' actions after their flight mean nothing
    flights = np.where(chosen[:, None] == 2, hover(steps), plan + [DOWN] * (steps - len(plan)))
    paid = np.zeros(30)
    for step in range(steps):
        paid += sim.step(flights[:, step : step + 1]).reward[:, 0]
    parts = sim.task.parts(sim.world)
    for env in range(30):
        task, part = sim.task.tasks[chosen[env]], parts[chosen[env]]
        expected = result_rewards(part.results[env, 0], task.better, task.scale)
        assert paid[env] == pytest.approx(float(expected)), env
    # by hand: JDG's and HWZ's goal 0.0269 away, 1 − 0.0269 (smaller is better, scale 1);
    # XDT 0.3 from the launch, 0.3 (larger is better, scale 1)
    assert paid[chosen != 2] == pytest.approx(1 - 0.0269, abs=1e-4)
    assert paid[chosen == 2] == pytest.approx(0.3)


def test_a_mixture_under_rules_has_no_result_reward():
    rules = {"altitude": {"max": 0.9}}
    with pytest.raises(ConfigError, match="task.reward: result with rules is not a reward"):
        ballooncomp.load_scenario("task:mixture", **{"task.reward": "result", "rules": rules})


def test_a_mixtures_components_are_its_tasks_each_chosen():
    from ballooncomp.tasks.mixture import TaskMixture

    config = ballooncomp.load_scenario("task:mixture").task.params
    assert TaskMixture.components(config) == {
        "jdg": {"chosen": 0},
        "hwz": {"chosen": 1},
        "xdt": {"chosen": 2},
    }
    twice = ballooncomp.load_scenario(
        "task:mixture", **{"task.tasks": [{"id": "jdg"}, {"id": "jdg", "goal": [0.3, 0.5, 0]}]}
    ).task.params
    assert TaskMixture.components(twice) == {"1-jdg": {"chosen": 0}, "2-jdg": {"chosen": 1}}
    chosen = ballooncomp.load_scenario("task:mixture", **{"task.chosen": 1}).task.params
    assert TaskMixture.components(chosen) == {}  # it flies one task already


def test_the_planner_flies_a_chosen_task_among_wider_ones_with_its_own_actions():
    """A mixture's task action is as wide as its widest task's (PDG declares one of ten
    goals); the planner flying its chosen MDD searches MDD's two actions, not ten, and finds
    the flight MDD alone plans (two markers 0.07 apart)."""
    scenario = ballooncomp.load_scenario(
        "task:mixture",
        **{"task.tasks": [{"id": "pdg"}, {"id": "mdd"}], "task.chosen": 1},
    )
    sim = Simulator(scenario, 1, 1)
    assert sim.actions.task == 10 and sim.task.meaningful_task_actions == 2
    from ballooncomp.pilots.episodes import fly_pilot

    flown = fly_pilot(scenario, "planner", 1, seed=0)
    alone = fly_pilot(ballooncomp.load_scenario("task:mdd"), "planner", 1, seed=0)
    assert flown.success == 1.0
    assert flown.flights[0].result == pytest.approx(alone.flights[0].result)
