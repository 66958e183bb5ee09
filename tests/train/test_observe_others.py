"""Agents that observe the other balloons of their world: trained, tested and flown in fleets."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from typer.testing import CliRunner

import ballooncomp
from ballooncomp.cli import app
from ballooncomp.core.errors import ConfigError, UserError
from ballooncomp.envs.rollout import ALONE, Fleet
from ballooncomp.pilots.scripted import RandomPilot
from ballooncomp.report.flights import learned_and_planned
from ballooncomp.train import rundir
from ballooncomp.train.config import load_train_config
from ballooncomp.train.evaluate import (
    agent_fleet,
    check_fits,
    evaluate_run,
    load_policy,
    test_flights,
)
from ballooncomp.train.runner import Trial

SCENARIO = {
    "name": "others",
    "max_steps": 30,
    "wind": {
        "kind": "layers",
        "altitudes": [0.0, 0.5, 1.0],
        "direction_deg": [90.0, 0.0, 45.0],
        "speed": [0.02, 0.02, 0.02],
    },
    "felt_steps": 2,
    "balloon": {
        "start": [0.5, 0.5, 0.2],
        "launch_area": {"low": [0.4, 0.4, 0.1], "high": [0.6, 0.6, 0.3]},
    },
    "task": {"id": "jdg", "goal": [0.6, 0.6, 0.0], "radius": 0.3},
}


def test_observe_others_needs_other_balloons():
    with pytest.raises(ConfigError, match=r"observe_others: .*balloons is 1: set balloons to 2"):
        load_train_config(None, preset="fast", observe_others=True)


def test_a_fleet_test_counts_every_balloon_in_round_robin_order():
    scenario = ballooncomp.load_scenario(SCENARIO)
    fleet = Fleet(3, True)
    flights = test_flights(RandomPilot.of(scenario), scenario, episodes=8, envs=2, fleet=fleet)
    # 2 worlds × 3 balloons are 6 slots, read in order; the 7th and 8th flights are the
    # second episodes of slots 0 and 1 (world 0, balloons 0 and 1)
    assert [(f.env, f.balloon) for f in flights] == [
        (0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2), (0, 0), (0, 1)
    ]  # fmt: skip
    budget = test_flights(RandomPilot.of(scenario), scenario, steps=100, envs=2, fleet=fleet)
    assert 0 < sum(flight.steps for flight in budget) <= 100
    # the observation of a balloon in a fleet of 3 holds the others: 4 + 3 floats for each
    alone = fleet._replace(balloons=1, others=False).simulator(scenario, 1).observation_size
    assert fleet.simulator(scenario, 1).observation_size == alone + 2 * (4 + 3)


@pytest.fixture(scope="module")
def observing_run(tmp_path_factory) -> Path:
    """A short run of two balloons per world, each observing the other."""
    out = tmp_path_factory.mktemp("observing") / "run"
    config = load_train_config(
        None,
        preset="fast",
        scenario=SCENARIO,
        balloons=2,
        observe_others=True,
        **{
            "ppo.num_envs": 2,
            "ppo.steps_per_iteration": 64,
            "ppo.minibatch_size": 32,
            "curriculum.schedule": "custom",
            "curriculum.parameter": "task.radius",
            "curriculum.values": [0.3],
            "curriculum.max_iterations": 2,
            "curriculum.test": {"episodes": 4, "envs": 2},
        },
    )
    torch.set_num_threads(1)
    trial = Trial(config, out)
    trial.run()
    # the figure `train` ends with flies the agent in its fleet
    assert learned_and_planned(trial, out / "flight.png").stat().st_size > 10_000
    return out


def test_an_observing_agent_is_trained_and_tested_in_its_fleet(observing_run: Path):
    _, checkpoint = load_policy(observing_run)
    assert checkpoint["others"] == 1
    assert agent_fleet(checkpoint) == Fleet(2, True)
    scenario = ballooncomp.load_scenario(SCENARIO)
    assert (
        checkpoint["agent"]["observation_size"]
        == Fleet(2, True).simulator(scenario, 1).observation_size
    )
    tests = rundir.read_jsonl(observing_run / rundir.TEST)
    assert tests and all(test["episodes"] == 4 for test in tests if test["kind"] == "train")
    report = evaluate_run(observing_run, episodes=6, greedy=True)
    assert report["greedy"].episodes == 6
    assert report["competition"].balloons == 2


def test_an_observing_agent_refuses_to_fly_alone(observing_run: Path):
    _, checkpoint = load_policy(observing_run)
    scenario = ballooncomp.load_scenario(SCENARIO)
    check_fits(scenario, checkpoint, 2)  # its own fleet fits
    with pytest.raises(
        UserError, match=r"observes 1 other balloon \(.* worlds of 2 balloons, not 1"
    ):
        check_fits(scenario, checkpoint)
    with pytest.raises(UserError, match=r"worlds of 2 balloons, not 3"):
        evaluate_run(observing_run, episodes=2, balloons=3)
    # an agent that flies alone keeps flying alone (checkpoints without the key included)
    assert agent_fleet({"task": 1}) == ALONE


def test_eval_as_pilots_flies_an_observing_agent_in_its_fleet(observing_run: Path):
    runner = CliRunner()
    result = runner.invoke(
        app,
        ["eval", str(observing_run), "--as-pilots", "--episodes", "3", "--seed", "5"],
        env={"COLUMNS": "200"},
    )
    assert result.exit_code == 0, result.output
    assert "of 6 flights: 3 episodes × 2 balloons, seeds 5 to 7" in result.output
    drawn = runner.invoke(
        app,
        ["render", str(observing_run), "--attempts", "2", "--out", str(observing_run / "f.png")],
    )
    assert drawn.exit_code == 0, drawn.output
    assert (observing_run / "f.png").stat().st_size > 10_000
    # a command that flies one balloon says why it cannot, without a traceback
    held = runner.invoke(app, ["eval", str(observing_run), "--held-out", "2"])
    assert held.exit_code == 2 and "observe_others" in held.output
    assert "Traceback" not in held.output
