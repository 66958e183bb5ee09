"""train, eval and render from the command line, bad input included."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from ballooncomp.cli import app
from ballooncomp.train import rundir
from ballooncomp.train.config import PRESETS
from ballooncomp.train.summary import RunSummary

runner = CliRunner()

TINY = [
    "--set",
    "ppo.steps_per_iteration=200",
    "--set",
    "ppo.epochs=2",
    "--set",
    "curriculum.max_iterations=2",
    "--set",
    "curriculum.test.steps=400",
    "--set",
    "curriculum.test.envs=4",
]


def run(*args):
    return runner.invoke(app, [str(a) for a in args], env={"COLUMNS": "200"})


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "two"
    result = run(
        "train", "--curriculum", "two_steps", "--seed", "1", "--out", out, "--quiet", *TINY
    )
    assert result.exit_code == 0, result.output
    return out, result.output


def test_train_writes_a_run_and_reports_it(trained):
    out, output = trained
    assert "two_steps curriculum, paper preset, seed 1" in output and "2 tasks" in output
    summary = RunSummary.read(out / rundir.SUMMARY)
    assert summary.tasks == 2 and summary.curriculum == "two_steps"
    assert rundir.versions(out) == [1, 2]
    # The final agent's greedy flight beside the planner's shortest (27 steps at 0.025).
    assert f"its flight beside the planner's: {out / rundir.FLIGHT}" in " ".join(output.split())
    assert (out / rundir.FLIGHT).read_bytes()[:4] == b"\x89PNG"


def test_resume_of_a_finished_run_gives_its_summary(trained):
    out, _ = trained
    result = run("train", "--out", out, "--resume", "--quiet")
    assert result.exit_code == 0, result.output
    assert "2 tasks" in result.output


def test_eval_reports_the_test_reward(trained):
    out, _ = trained
    result = run("eval", out, "--episodes", "10", "--greedy")
    assert result.exit_code == 0, result.output
    assert "agent version 2 on paper (greedy)" in result.output
    assert "of 10 episodes" in result.output and "(stochastic)" not in result.output
    result = run("eval", out, "--vertical-speed", "0.25", "--version", "1")
    assert result.exit_code == 0, result.output
    assert "agent version 1 on paper (stochastic): success rate" in result.output
    assert "agent version 1 on paper (greedy): success rate" in result.output


def test_eval_as_pilots_flies_the_agent_on_the_pilots_episodes(trained, tmp_path, monkeypatch):
    """Episode i in its own environment seeded --seed + i, greedy: the episodes --pilot flies."""
    from ballooncomp.pilots import episodes as pilot_episodes

    out, _ = trained
    flown = []
    real = pilot_episodes.Rollout

    def spy(sim, pilot, seed, **kwargs):
        flown.append((sim.num_envs, seed, type(pilot).__name__))
        return real(sim, pilot, seed=seed, **kwargs)

    monkeypatch.setattr(pilot_episodes, "Rollout", spy)
    result = run("eval", out, "--as-pilots", "--episodes", "30", "--seed", "7", "--version", "1")
    assert result.exit_code == 0, result.output
    assert f"agent version 1 of {out} (greedy) on paper: success rate" in " ".join(
        result.output.split()
    )
    assert "of 30 episodes, seeds 7 to 36" in " ".join(result.output.split())
    assert flown == [(25, 7, "AgentPilot"), (5, 32, "AgentPilot")]
    for bad, message in (
        (["--balloons", "2"], "drop --balloons"),
        (["--pilot", "mpc"], "not --pilot"),
        (["--scenario", "examples/scenarios/thermal.yaml"], "test it on a scenario like its own"),
    ):
        result = run("eval", out, "--as-pilots", *bad)
        assert result.exit_code == 2 and message in result.output, result.output


def test_render_draws_flights(trained, tmp_path):
    out, _ = trained
    result = run("render", out, "--out", tmp_path / "flights.png", "--attempts", "5")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "flights.png").read_bytes()[:4] == b"\x89PNG"


def test_render_a_video(trained, tmp_path):
    pytest.importorskip("moviepy")
    out, _ = trained
    result = run(
        "render", out, "--version", "1", "--out", tmp_path / "flight.mp4", "--attempts", "3"
    )
    assert result.exit_code == 0, result.output
    assert (tmp_path / "flight.mp4").stat().st_size > 1000


def test_config_files_and_flags(tmp_path):
    config = tmp_path / "train.json"
    config.write_text(
        json.dumps({"preset": "fast", "curriculum": {"schedule": "custom", "values": [0.25]}})
    )
    result = run(
        "train",
        config,
        "--seed",
        "2",
        "--out",
        tmp_path / "run",
        "--quiet",
        *TINY,
        "--set",
        "ppo.steps_per_iteration=64",
        "--set",
        "ppo.minibatch_size=32",
    )
    assert result.exit_code == 0, result.output
    saved = rundir.read_mapping(tmp_path / "run" / rundir.CONFIG)
    assert saved["preset"] == "fast" and saved["seed"] == 2
    assert saved["ppo"]["learning_rate"] == PRESETS["fast"].ppo["learning_rate"]  # the preset's
    assert saved["ppo"]["minibatch_size"] == 32  # the flag's, over the preset's


def test_tensorboard_logs_namespaced_scalars(tmp_path):
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    logs = tmp_path / "tb"
    result = run(
        "train",
        "--curriculum",
        "from_scratch",
        "--out",
        tmp_path / "run",
        "--quiet",
        "--tensorboard",
        logs,
        *TINY,
    )
    assert result.exit_code == 0, result.output
    events = EventAccumulator(str(logs))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"train/episode_reward", "train/success", "test/success", "curriculum/task"} <= tags


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("train", "missing.yaml"), "no training config file 'missing.yaml'"),
        (("train", "--curriculum", "fastest"), "curriculum.schedule: must be 'fast'"),
        (("train", "--preset", "slow"), "preset: must be 'paper' or 'fast'"),
        (("train", "--scenario", "nowhere.yaml"), "no scenario file 'nowhere.yaml'"),
        (("train", "--device", "cuda:0"), "no CUDA device"),
        (("train", "--set", "ppo.epochs=0"), "ppo.epochs: must be at least 1"),
        (("eval", "/"), "is not a run directory"),
        (("eval", "nowhere"), "is not a directory"),
        (("render", "nowhere"), "is not a directory"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(args, message):
    result = run(*args)
    assert result.exit_code == 2, result.output
    assert message in result.output and "Traceback" not in result.output


def test_an_existing_run_needs_resume(trained):
    out, _ = trained
    result = run("train", "--out", out, "--quiet")
    assert result.exit_code == 2 and "--resume" in result.output


def test_resume_with_the_same_options_continues_the_run(trained):
    out, _ = trained
    result = run(
        "train",
        "--curriculum",
        "two_steps",
        "--seed",
        "1",
        "--out",
        out,
        "--resume",
        "--quiet",
        *TINY,
    )
    assert result.exit_code == 0, result.output
    assert "two_steps curriculum, paper preset, seed 1" in result.output


def test_resume_refuses_options_the_run_was_not_made_with(trained):
    out, _ = trained
    before = (out / rundir.CONFIG).read_bytes()
    result = run(
        "train", "--out", out, "--resume", "--seed", "2", "--set", "ppo.learning_rate=0.001"
    )
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert "seed: the run has 1, this asks for 2" in result.output
    assert "ppo.learning_rate: the run has 0.00025, this asks for 0.001" in result.output
    assert "choose another --out" in result.output
    assert (out / rundir.CONFIG).read_bytes() == before
