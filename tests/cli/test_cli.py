"""The command line, through typer's CliRunner: results, and bad input as exit code 2."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from ballooncomp.cli import app

runner = CliRunner()


def run(*args: str):
    return runner.invoke(app, list(args), env={"COLUMNS": "200"})


def test_tasks_lists_the_built_ins_with_their_sources():
    result = run("tasks")
    assert result.exit_code == 0
    for text in ("jdg", "Judge Declared Goal", "hwz", "xdt", "larger", "ballooncomp"):
        assert text in result.output


def test_fly_plans_the_shortest_flight_and_writes_the_figure(tmp_path):
    figure = tmp_path / "flight.png"
    result = run("fly", "paper", "--set", "vertical_speed=0.25", "--out", str(figure))
    assert result.exit_code == 0, result.output
    assert "6 steps" in result.output and "finished, success, reward 1" in result.output
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fly_random_policy(tmp_path):
    result = run(
        "fly",
        "examples/scenarios/hwz.yaml",
        "--policy",
        "random",
        "--seed",
        "3",
        "--out",
        str(tmp_path / "f.png"),
    )
    assert result.exit_code == 0, result.output


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("fly", "missing.yaml"), "no scenario file 'missing.yaml'"),
        (
            ("fly", "--set", "vertical_speed=-1"),
            "balloon.vertical_speed: must be greater than 0.0, got -1",
        ),
        (("fly", "--set", "radius"), "--set 'radius': write KEY=VALUE"),
        (("fly", "--policy", "greedy"), "unknown pilot 'greedy'; use one of planner, random"),
        (("fly", "--set", "task.id=nope"), "unknown task id 'nope'"),
        (("fly", "[/x]"), "no scenario file '[/x]'"),  # printed as text, not as markup
        (("fly", "--out", "."), "is a directory"),
        (("fly", "--seed", "-1"), "Invalid value for '--seed'"),
        (("bench", "env", "--repeats", "0"), "Invalid value for '--repeats'"),
        (("bench", "env", "--seconds", "nan"), "--seconds"),
        (("bench", "train", "--preset", "slow"), "unknown preset 'slow'; use paper, fast"),
        (("bench", "train", "--curriculum", "nope"), "unknown experiment 'nope'"),
        (("eval",), "give a run directory to test its agent, or --pilot NAME"),
        (("eval", "--pilot", "mpc"), "--pilot flies a scenario: give --scenario FILE"),
        (("eval", "runs/x", "--pilot", "mpc"), "give a run directory or --pilot, not both"),
        (("eval", "--pilot", "mpc", "--scenario", "paper", "--greedy"), "drop --greedy"),
        (("eval", "--pilot", "nope", "--scenario", "paper"), "unknown pilot 'nope'; use one of"),
        (
            ("eval", "--pilot", "mpc", "--scenario", "task:mdt"),
            "carries a flight state its verdicts read",
        ),
    ],
)
def test_bad_input_is_one_clear_message_and_exit_code_2(args, message):
    result = run(*args)
    assert result.exit_code == 2
    assert message in result.output
    assert "Traceback" not in result.output


def test_fly_random_with_a_task_action(tmp_path):
    result = run("fly", "--policy", "random", "--set", "task.id=jdm", "--out", str(tmp_path / "f"))
    assert result.exit_code == 0, result.output
    assert (tmp_path / "f.png").exists()  # the suffix is added, and reported
    assert "f.png" in result.output


def test_help_describes_every_command():
    result = run("--help")
    assert result.exit_code == 0
    for command in ("tasks", "fly", "bench"):
        assert command in result.output


@pytest.mark.parametrize(
    ("command", "extra"),
    [("reproduce", "[ray] extra"), ("train", "[tensorboard] extra"), ("render", "[video] extra")],
)
def test_help_names_the_extras(command, extra):
    # rich reads "[ray]" as markup and drops it unless escaped
    result = run(command, "--help")
    assert result.exit_code == 0
    assert extra in result.output
