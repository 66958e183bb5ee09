"""Bad input: refused before anything is written, in well under a second for runaway files,
with one message naming the field, the value and the fix."""

from __future__ import annotations

import json
import time

import pytest

import ballooncomp
from ballooncomp.core.errors import ConfigError
from ballooncomp.envs.conventions import InvalidActionError
from ballooncomp.envs.vector import BalloonVectorEnv
from ballooncomp.scenario.builtin import builtin, reference

from .conftest import refused, run_capped, run_cli, snapshot

ALIAS_BOMB = """\
a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]
b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]
c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]
d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]
e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]
f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]
g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]
h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]
i: &i [*h,*h,*h,*h,*h,*h,*h,*h,*h]
"""


#: CPU seconds of this process a refusal may take: process time, not wall time, so that a busy
#: machine (other processes on its cores) does not count; a runaway file (10⁹ values of an alias
#: bomb, a parser recursing 100,000 levels) takes minutes
CPU_SECONDS = 5.0


def quickly_refused(tmp_path, name: str, text: str, message: str) -> None:
    path = tmp_path / name
    path.write_text(text)
    started = time.process_time()
    with pytest.raises(ConfigError, match=message):
        ballooncomp.load_scenario(path)
    assert time.process_time() - started < CPU_SECONDS


def test_a_yaml_alias_bomb_is_refused_at_once(tmp_path):
    assert len(ALIAS_BOMB) < 500
    quickly_refused(tmp_path, "bomb.yaml", ALIAS_BOMB, "more than 200,000 values")


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("nested.yaml", "[" * 3000 + "]" * 3000),
        ("nested.json", "[" * 100_000 + "]" * 100_000),
        ("nested.toml", "a = " + "[" * 3000 + "]" * 3000),
    ],
)
def test_deep_nesting_is_refused_at_once(tmp_path, name, text, monkeypatch):
    import tomllib

    import yaml

    from ballooncomp.core import files

    def never(*args, **kwargs):
        raise AssertionError("the file was parsed: its nesting is checked before")

    monkeypatch.setattr(yaml, "load", never)  # refused before any parser builds it
    monkeypatch.setattr(files.json, "loads", never)
    monkeypatch.setattr(tomllib, "loads", never)
    quickly_refused(tmp_path, name, text, "nest")


def test_a_huge_file_is_refused_unread(tmp_path):
    path = tmp_path / "huge.yaml"
    with path.open("w") as stream:
        stream.write("name: x\n" + "#" * 9_000_000)
    started = time.process_time()
    with pytest.raises(ConfigError, match="larger than the 8,000,000"):
        ballooncomp.load_scenario(path)
    assert time.process_time() - started < CPU_SECONDS


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("twice.yaml", "name: a\nmax_steps: 10\nmax_steps: 20\n"),
        ("twice.json", '{"max_steps": 10, "max_steps": 20}'),
    ],
)
def test_a_key_given_twice_is_an_error(tmp_path, name, text):
    quickly_refused(tmp_path, name, text, "given twice")


def test_a_grid_of_a_million_stations_is_refused_at_once():
    shape = [100, 100, 100]
    data = builtin("paper")
    data["wind"] = {"kind": "grid", "shape": shape, "direction_deg": [], "speed": []}
    started = time.process_time()
    with pytest.raises(ConfigError, match="1,000,000 stations, more than 10,000"):
        ballooncomp.load_scenario(data)
    assert time.process_time() - started < CPU_SECONDS


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"vertical_speed": True}, "balloon.vertical_speed: must be a number"),
        ({"max_steps": 2.5}, "max_steps: must be a whole number"),
        ({"task.radius": "0.05"}, "task.radius: must be a number"),
        ({"start": [0.5, True, 0.0]}, "balloon.start[1]: must be a number"),
    ],
)
def test_booleans_and_strings_are_not_numbers(override, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        ballooncomp.load_scenario("paper", **override)


def test_an_inverse_distance_power_that_would_overflow_is_refused():
    data = builtin("paper")
    data["wind"] = {
        "kind": "stations",
        "positions": [[0, 0, 0], [1, 1, 1]],
        "direction_deg": [0, 90],
        "speed": [0.01, 0.02],
        "lookup": "idw",
        "power": 1e6,
    }
    with pytest.raises(ConfigError, match="wind.power: must be at most 64"):
        ballooncomp.load_scenario(data)


@pytest.mark.parametrize("count", [2.5, True, 0, "3"])
def test_counts_are_integers(count):
    with pytest.raises(ValueError, match="must be an integer of at least 1"):
        BalloonVectorEnv(count)
    with pytest.raises(ValueError, match="must be an integer of at least 1"):
        ballooncomp.make_parallel("paper", num_balloons=count)


def test_an_action_for_an_unknown_agent_is_an_error():
    env = ballooncomp.make_parallel("paper", num_balloons=2)
    env.reset(seed=0)
    with pytest.raises(InvalidActionError, match=r"unknown agents \['balloon_7'\]"):
        env.step({"balloon_0": 1, "balloon_1": 1, "balloon_7": 1})


# ------------------------------------------------------------ nothing written first
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ("--set", "curriculum.parameter=balloon.colour"),
            "curriculum.parameter: the fast schedule",
        ),
        (
            (
                "--curriculum",
                "custom",
                "--set",
                "curriculum.parameter=balloon.colour",
                "--set",
                "curriculum.values=[1]",
            ),
            "curriculum.values[0]: 1 as balloon.colour",
        ),
        (
            ("--curriculum", "custom", "--set", "curriculum.values=[0.25, 2.0]"),
            "curriculum.values[1]",
        ),
        (("--set", "seed=1e20"), "seed"),
        (("--set", "seed=99999999999"), "seed: must be at most 4294967295"),
        (("--set", "ppo.hidden=[0]"), "ppo.hidden[0]"),
    ],
)
def test_a_refused_training_writes_nothing_and_the_corrected_one_runs(tmp_path, args, message):
    out = tmp_path / "run"
    refused(run_cli("train", "--out", out, "--quiet", *args), message)
    assert not out.exists() and snapshot(tmp_path) == {}


def test_the_corrected_command_then_runs(tmp_path):
    out = tmp_path / "run"
    base = (
        "train",
        "--out",
        out,
        "--quiet",
        "--curriculum",
        "custom",
        "--set",
        "curriculum.max_iterations=1",
    )
    base += ("--set", "ppo.steps_per_iteration=100", "--set", "curriculum.test.steps=100")
    refused(run_cli(*base, "--set", "curriculum.values=[2.0]"), "curriculum.values[0]")
    assert not out.exists()
    assert run_cli(*base, "--set", "curriculum.values=[0.25]").exit_code == 0


def test_out_at_a_file_says_so(tmp_path):
    file = tmp_path / "taken"
    file.write_text("mine")
    refused(run_cli("train", "--out", file, "--quiet"), "is a file; give a folder")
    refused(
        run_cli("reproduce", "--out", file, "--quiet", "--trials", 1), "is a file; give a folder"
    )
    assert file.read_text() == "mine"


def test_an_unknown_backend_writes_no_manifest(tmp_path):
    refused(
        run_cli("reproduce", "--out", tmp_path / "r", "--backend", "bogus", "--quiet"),
        "unknown backend 'bogus'",
    )
    assert not (tmp_path / "r").exists()


def test_eval_refuses_a_scenario_the_agent_does_not_fit(finished_run, tmp_path):
    hwz = tmp_path / "hwz.json"
    hwz.write_text(json.dumps(reference("hwz")))  # two goals: 70 floats, not 67
    refused(
        run_cli("eval", finished_run, "--scenario", hwz), "observes 67 floats", "gives 70 floats"
    )


# ------------------------------------------------------------------------ the planner
def test_the_planner_stays_within_a_memory_cap_and_says_it_found_nothing(tmp_path):
    data = builtin("paper")
    data["wind"]["lookup"] = "linear"  # states never coincide: the frontier doubles each step
    data["task"]["goal"] = [0.9, 0.9, 0.0]  # no flight reaches it
    data["max_steps"] = 80
    scenario = tmp_path / "linear.json"
    scenario.write_text(json.dumps(data))
    done = run_capped(
        "fly", scenario, "--out", tmp_path / "f.png", limit=1_500_000_000, timeout=120
    )
    assert done.returncode == 2, done.stderr
    assert "no successful flight found" in done.stderr and "20,000 states per step" in done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "f.png").exists()


def test_a_long_training_log_reads_and_one_beyond_the_log_limit_is_refused(tmp_path, monkeypatch):
    """A paper-preset trial from scratch logs about 12 MB: more than a configuration may be (a
    bug: the report refused it), within the JSON-lines bound."""
    from ballooncomp.core import files

    path = tmp_path / "train.jsonl"
    line = '{"episode": 1, "reward": 0.0, "success": false, "steps": 7, "total_steps": 8}\n'
    path.write_text(line * (files.MAX_BYTES // len(line) + 1000))
    assert path.stat().st_size > files.MAX_BYTES
    assert len(files.read_json_lines(path)) == files.MAX_BYTES // len(line) + 1000
    monkeypatch.setattr(files, "MAX_LOG_BYTES", path.stat().st_size - 1)
    with pytest.raises(ConfigError, match="larger than the .* a JSON-lines file may be"):
        files.read_json_lines(path)
