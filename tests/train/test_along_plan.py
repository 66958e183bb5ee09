"""A guide flies the first share of every flight; the along_plan curriculum starts the pilot
along the planner's flight and moves the handover back to the launch."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
import pytest
import torch

import ballooncomp
from ballooncomp.core.errors import ConfigError, UserError
from ballooncomp.envs.rollout import Rollout
from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots.scripted import PlanPilot, RandomPilot, plan_in
from ballooncomp.train.config import load_train_config, run_config
from ballooncomp.train.networks import MLPAgent
from ballooncomp.train.ppo import Collector
from ballooncomp.train.runner import Trial
from ballooncomp.train.schedules import ALONG_PLAN_SHARES, GUIDE_PARAMETER

FAST = {"vertical_speed": 0.25}


def guided(scenario, actions, share):
    return ballooncomp.load_scenario(scenario, guide={"actions": actions, "share": share})


def test_the_guide_flies_its_share_whatever_the_pilot_does():
    paper = ballooncomp.load_scenario("paper", **FAST)
    plan = plan_in(paper)
    scenario = guided(paper, plan.tolist(), 0.5)
    steps = scenario.guide.steps
    assert steps == len(plan) // 2 > 0
    # A random pilot in the guided scenario flies the plan's first steps exactly, then its own.
    flown = Rollout(Simulator(scenario, 3, 1), RandomPilot.of(scenario), seed=1).run_each()
    planned = Rollout(Simulator(paper, 1, 1), PlanPilot(plan), seed=1).run_each()[0]
    for flight in flown:
        np.testing.assert_array_equal(flight.actions[:steps], plan[:steps])
        np.testing.assert_array_equal(flight.positions[: steps + 1], planned.positions[: steps + 1])
    assert len({tuple(f.actions[steps:].tolist()) for f in flown}) > 1  # its own from there


def test_a_guide_of_share_zero_changes_nothing():
    paper = ballooncomp.load_scenario("paper", **FAST)
    scenario = guided(paper, plan_in(paper).tolist(), 0.0)
    pilot = RandomPilot.of(paper)
    ours = Rollout(Simulator(scenario, 4, 1), pilot, seed=3).run(8)
    theirs = Rollout(Simulator(paper, 4, 1), pilot, seed=3).run(8)
    assert [(f.steps, f.reward) for f in ours] == [(f.steps, f.reward) for f in theirs]


def test_the_gymnasium_env_flies_the_guide_first():
    paper = ballooncomp.load_scenario("paper", **FAST)
    plan = plan_in(paper)
    env = gymnasium.make("ballooncomp/JDG-v0", scenario=guided(paper, plan.tolist(), 0.5))
    alone = gymnasium.make("ballooncomp/JDG-v0", scenario=paper)
    env.reset(seed=0)
    alone.reset(seed=0)
    for step in range(len(plan) // 2):
        ours, *_ = env.step(1 - int(plan[step]))  # the opposite: ignored
        theirs, *_ = alone.step(int(plan[step]))
        np.testing.assert_array_equal(ours["position"], theirs["position"])
    ours, *_ = env.step(1 - int(plan[len(plan) // 2]))  # handed over: its own action now
    theirs, *_ = alone.step(int(plan[len(plan) // 2]))
    assert not np.array_equal(ours["position"], theirs["position"])


def test_the_guide_of_a_task_with_its_own_action():
    # XDD's plan drops markers: [vertical, task] pairs, the drops flown by the guide too.
    xdd = ballooncomp.load_scenario("task:xdd")
    plan = plan_in(xdd)
    assert plan.ndim == 2
    scenario = guided(xdd, plan.tolist(), 0.9)
    flight = Rollout(Simulator(scenario, 1, 1), RandomPilot.of(scenario), seed=0).run_each()[0]
    np.testing.assert_array_equal(
        flight.actions[: scenario.guide.steps], plan[: scenario.guide.steps]
    )
    # WSD's choices follow its parameters (a declaration among its launch points): accepted.
    wsd = ballooncomp.load_scenario("task:wsd")
    assert max(action[1] for action in plan_in(wsd).tolist()) > 1
    guided(wsd, plan_in(wsd).tolist(), 0.5)


def test_guided_steps_are_no_transitions_of_the_pilot():
    paper = ballooncomp.load_scenario("paper", **FAST)
    scenario = guided(paper, plan_in(paper).tolist(), 0.75)
    torch.manual_seed(0)
    sim = Simulator(scenario, 4, 1)
    policy = MLPAgent(sim.observation_size, sim.actions.nvec, (8,)).policy()
    samples = Collector(sim, seed=0).collect(policy, 200, np.random.default_rng(0))
    # Most of each flight is the guide's: the rows grew until 200 of the pilot's were in.
    assert 200 <= samples.valid.sum() < 204
    assert len(samples.valid) > 200 // 4
    guided_rows = ~samples.valid
    assert guided_rows.any() and samples.ended[guided_rows].all()  # GAE stops there


def test_a_bad_guide_is_one_message_naming_the_field():
    paper = ballooncomp.load_scenario("paper")
    for actions, words in (
        ([0, 2], "guide.actions[1]: the vertical action 2 is not one of 0..1"),
        ([[0, 1]], "which has no action of its own"),
        ([0] * 201, "201 actions for a flight of at most 200 steps"),
    ):
        with pytest.raises(ConfigError) as error:
            guided(paper, actions, 0.5)
        assert words in str(error.value)
    with pytest.raises(ConfigError, match="share"):
        guided(paper, [0, 1], 1.0)
    xdd = ballooncomp.load_scenario("task:xdd")
    with pytest.raises(ConfigError, match="the task action 7 is not one of"):
        guided(xdd, [[0, 7]], 0.5)


def test_along_plan_starts_along_the_planner_flight():
    config = load_train_config(
        {"scenario": "paper", "preset": "fast", "curriculum": {"schedule": "along_plan"}}
    )
    paper = ballooncomp.load_scenario("paper")
    plan = plan_in(paper)
    assert config.curriculum.parameter == GUIDE_PARAMETER
    assert config.curriculum.values == ALONG_PLAN_SHARES
    assert config.final_scenario.guide.actions == plan.tolist()
    assert config.final_scenario.guide.steps == 0  # the final task is the task itself
    steps = [config.task_scenarios(share).guide.steps for share in ALONG_PLAN_SHARES]
    assert steps == [int(share * len(plan)) for share in ALONG_PLAN_SHARES]
    assert steps == sorted(steps, reverse=True) and steps[0] > 0


@pytest.mark.parametrize(
    ("curriculum", "words"),
    [
        ({"values": [0.5, 0.2]}, "end with 0"),
        ({"values": [1.5, 0.0]}, "give a number in [0, 1)"),
        ({"parameter": "max_steps"}, "remove parameter"),
    ],
)
def test_along_plan_refuses_bad_fields(curriculum, words):
    with pytest.raises(ConfigError) as error:
        load_train_config(
            {"scenario": "paper", "curriculum": {"schedule": "along_plan", **curriculum}}
        )
    assert words in str(error.value)


def test_along_plan_needs_a_planned_flight():
    mixture = {"scenario": "task:mixture", "curriculum": {"schedule": "along_plan"}}
    with pytest.raises(ConfigError) as error:
        load_train_config(mixture)
    assert "curriculum.schedule: along_plan starts along the planner's flight" in str(error.value)
    paper = ballooncomp.load_scenario("paper")
    half = guided(paper, plan_in(paper).tolist(), 0.5).to_dict()
    with pytest.raises(ConfigError, match="scenario.guide.share: is 0.5"):
        load_train_config({"scenario": half, "curriculum": {"schedule": "along_plan"}})


def test_an_along_plan_run_reads_back_without_planning(tmp_path: Path, monkeypatch):
    config = {
        "scenario": ballooncomp.load_scenario("paper", **FAST).to_dict(),
        "preset": "fast",
        "ppo": {"steps_per_iteration": 128, "epochs": 1},
        "curriculum": {
            "schedule": "along_plan",
            "values": [0.5, 0.0],
            "max_iterations": 2,
            "test": {"episodes": 2, "envs": 2},
        },
    }
    summary = Trial(load_train_config(config), tmp_path / "run").run()
    assert [task.value for task in summary.task_list] == [0.5, 0.0]
    assert summary.training_steps >= 128 * 2  # an iteration of each task at least

    def no_planning(scenario):
        raise AssertionError("planned again")

    monkeypatch.setattr("ballooncomp.pilots.scripted.guide_flight", no_planning)
    saved = run_config(tmp_path / "run")
    assert saved.final_scenario.guide.share == 0.0
    assert saved.curriculum.values == [0.5, 0.0]


def test_a_guide_that_ends_every_flight_is_an_error_not_a_hang():
    # Descending from the launch lands at once: no flight reaches the handover, so no step
    # is ever the pilot's; the collection says so once its rows have grown 64 times.
    paper = ballooncomp.load_scenario("paper")
    scenario = guided(paper, [0] * 200, 0.9)
    torch.manual_seed(0)
    sim = Simulator(scenario, 4, 1)
    policy = MLPAgent(sim.observation_size, sim.actions.nvec, (8,)).policy()
    with pytest.raises(UserError, match="the scenario's guide flies nearly every flight"):
        Collector(sim, seed=0).collect(policy, 40, np.random.default_rng(0))


def test_every_balloon_of_a_world_flies_the_guide():
    paper = ballooncomp.load_scenario("paper", **FAST)
    plan = plan_in(paper)
    scenario = guided(paper, plan.tolist(), 0.5)
    flights = Rollout(Simulator(scenario, 2, 3), RandomPilot.of(scenario), seed=2).run_each()
    steps = scenario.guide.steps
    for flight in flights:
        np.testing.assert_array_equal(flight.actions[:steps], plan[:steps])
        np.testing.assert_array_equal(
            flight.positions[: steps + 1], flights[0].positions[: steps + 1]
        )


def test_planners_plan_the_whole_flight_and_competitions_refuse_a_guide():
    from ballooncomp.competition.fly import flight_scenario
    from ballooncomp.competition.model import FlightSpec

    paper = ballooncomp.load_scenario("paper", **FAST)
    plan = plan_in(paper)
    scenario = guided(paper, [1 - int(a) for a in plan], 0.5)  # a guide the plan contradicts
    np.testing.assert_array_equal(plan_in(scenario), plan)
    spec = FlightSpec(name="guided", scenario=scenario.to_dict())
    with pytest.raises(ConfigError, match="a competition's flights are its pilots' alone"):
        flight_scenario(spec, Path("."))


def test_a_share_of_no_step_is_refused():
    with pytest.raises(ConfigError) as error:
        load_train_config(
            {"scenario": "paper", "curriculum": {"schedule": "along_plan", "values": [0.01, 0.0]}}
        )
    assert "curriculum.values[0]: a share of 0.01 of the planner's" in str(error.value)
    assert "flight is no step" in str(error.value)


def test_a_long_bad_value_is_not_echoed_whole():
    with pytest.raises(ConfigError) as error:
        load_train_config(
            {
                "scenario": "paper",
                "curriculum": {"schedule": "along_plan", "parameter": "x" * 10_000},
            }
        )
    assert len(str(error.value)) < 400


def test_a_task_declaring_an_unknown_learning_is_refused():
    from ballooncomp.task import Learning

    with pytest.raises(ValueError, match="Learning.curriculum is 'vertical_speed' or 'along_plan'"):
        Learning("along-plan")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="Learning.reward is None"):
        Learning(reward="dense")  # type: ignore[arg-type]
    with pytest.raises(
        ValueError, match="Learning.stages is None or, with curriculum .along_plan., a whole number"
    ):
        Learning(stages=10)  # along the vertical speed: no stages to declare
    for stages in (0, 101, True, 2.5):
        with pytest.raises(ValueError, match="Learning.stages"):
            Learning("along_plan", stages=stages)  # type: ignore[arg-type]
    for prior in (0, 1, 1.5, True, "0.9"):
        with pytest.raises(ValueError, match="Learning.task_action_prior is None or a probability"):
            Learning(task_action_prior=prior)  # type: ignore[arg-type]


def test_a_task_declares_how_many_stages_the_handover_moves_back_in():
    from ballooncomp.task import Learning

    assert Learning("along_plan").shares() is None  # the curriculum's default
    assert Learning("along_plan", stages=5).shares() == [0.8, 0.6, 0.4, 0.2, 0.0]
    assert Learning("along_plan", stages=4).shares() == [0.75, 0.5, 0.25, 0.0]
    assert Learning("along_plan", stages=1).shares() == [0.0]  # the task from its launch
