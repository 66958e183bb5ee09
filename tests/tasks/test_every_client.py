"""Every task of the catalogue with the clients: PettingZoo's API test at 1, 2 and 8 balloons,
the planner's flight on the reference scenario, and a short training run from the CLI."""

from __future__ import annotations

import pytest
from pettingzoo.test import parallel_api_test
from typer.testing import CliRunner

import ballooncomp
from ballooncomp.cli import app
from ballooncomp.envs.parallel import BalloonParallelEnv
from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots.by_name import make_pilot
from ballooncomp.report.flights import fly_one
from ballooncomp.task import registry

#: the tasks ballooncomp ships (a plug-in installed beside it is tested by its own package)
BUILT_IN = [
    task_id
    for task_id, (_, source) in registry.task_sources().items()
    if source.startswith("ballooncomp ")
]


def test_the_catalogue_is_complete():
    fai = [
        "jdg",
        "pdg",
        "hwz",
        "fin",
        "fon",
        "hnh",
        "wsd",
        "gbm",
        "crt",
        "rta",
        "elb",
        "lrn",
        "mdt",
        "sfl",
        "mdd",
        "xdt",
        "xdi",
        "xdd",
        "ang",
        "3dt",
    ]
    assert set(fai) <= set(BUILT_IN)


@pytest.mark.parametrize("balloons", [1, 2, 8])
@pytest.mark.parametrize("task_id", BUILT_IN)
def test_parallel_api(task_id, balloons):
    env = BalloonParallelEnv(f"task:{task_id}", num_balloons=balloons)
    parallel_api_test(env, num_cycles=50)


@pytest.mark.parametrize("task_id", BUILT_IN)
def test_make_parallel_takes_the_gymnasium_id(task_id):
    env = ballooncomp.make_parallel(ballooncomp.env_id(task_id), num_balloons=2)
    observations, _ = env.reset(seed=0)
    assert set(observations) == {"balloon_0", "balloon_1"}


@pytest.mark.parametrize("task_id", BUILT_IN)
def test_the_planner_earns_a_result_on_the_reference_scenario(task_id):
    # The episode seed 0 draws, fixed (the reference scenario itself where nothing is drawn).
    drawn = Simulator(ballooncomp.load_scenario(f"task:{task_id}"), 1, 1)
    drawn.reset(seed=0)
    scenario = drawn.episode_scenario(0)
    flight = fly_one(scenario, make_pilot("planner", scenario), 0)
    assert flight.result is not None and flight.success, flight


@pytest.mark.parametrize("task_id", BUILT_IN)
def test_a_short_training_run_from_the_command_line(tmp_path, task_id):
    run = tmp_path / "run"
    result = CliRunner().invoke(
        app,
        [
            "train",
            "--scenario", f"task:{task_id}",
            "--preset", "fast",
            "--curriculum", "custom",
            "--set", "curriculum.values=[0.25]",
            "--set", "curriculum.max_iterations=1",
            "--set", "ppo.steps_per_iteration=200",
            "--set", "curriculum.test.steps=200",
            "--out", str(run),
            "--quiet",
        ],
        env={"COLUMNS": "200"},
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert (run / "summary.json").exists()
