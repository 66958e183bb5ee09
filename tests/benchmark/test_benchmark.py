"""The benchmark: its score by hand, a run end to end, resume, refusals, a third party's
algorithm."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ballooncomp.benchmark import algorithms, protocol, suite
from ballooncomp.benchmark.algorithms import Trained, register_algorithm
from ballooncomp.cli import app
from ballooncomp.core.errors import UserError
from ballooncomp.envs.rollout import Flight
from ballooncomp.scenario import load_scenario


def flight(result: float | None) -> Flight:
    empty = np.empty(0)
    return Flight(0, 0, empty, empty, 1, 0.0, "finished", result, False)


def test_an_episode_is_worth_its_result_reward():
    # JDG: smaller is better, scale 1: 1 − result, at least 0; no result, 0
    scenario = protocol.reference_scenario("jdg")
    values = protocol.episode_values([flight(0.25), flight(None), flight(1.5)], scenario)
    assert values.tolist() == [0.75, 0.0, 0.0]
    # XDT: larger is better, scale 1: the distance itself
    scenario = protocol.reference_scenario("xdt")
    assert protocol.episode_values([flight(0.4)], scenario).tolist() == [0.4]
    # RTA: steps to the area, smaller is better, scale 200 steps (it was 1: every arrival 0)
    scenario = protocol.reference_scenario("rta")
    assert protocol.episode_values([flight(50), flight(17)], scenario).tolist() == [0.75, 0.915]


def test_the_normalised_score_puts_random_at_0_and_the_planner_at_1():
    assert protocol.normalised(0.6, 0.2, 1.0) == pytest.approx(0.5)
    assert protocol.normalised(0.1, 0.2, 1.0) == pytest.approx(-0.125)
    assert protocol.normalised(0.5, 0.5, 0.5) is None  # the planner no better than random
    assert protocol.normalised(0.5, 0.2, None) is None  # the planner could not fly it


def test_a_benchmark_runs_end_to_end_and_resumes(tmp_path, monkeypatch):
    out = tmp_path / "bench"
    data = suite.run_benchmark(out, tasks=["jdg"], algos=["hover"], seeds=2, budget=10, episodes=4)
    keys = sorted((r["algo"], r["seed"]) for r in data["rows"])
    # random flies every seed; the planner and hover are seedless: one each
    assert keys == [("hover", 0), ("planner", 0), ("random", 0), ("random", 1)]
    rows = {(r["algo"], r["seed"]): r for r in data["rows"]}
    randoms = [rows["random", 0]["normalised"], rows["random", 1]["normalised"]]
    assert np.mean(randoms) == pytest.approx(0.0) and rows["planner", 0]["normalised"] == 1.0
    assert rows["planner", 0]["success"] == 1.0 and rows["planner", 0]["episodes"] == 4
    stored = json.loads((out / "benchmark.json").read_text())
    assert stored["protocol"] == {"budget": 10, "episodes": 4}
    assert stored["made_by"]["commit"]
    assert {row["commit"] for row in stored["rows"]} == {stored["made_by"]["commit"]}
    table = (out / "benchmark.md").read_text()
    assert "| jdg | 0.00 (" in table and "| **mean over tasks** |" in table
    assert (out / "benchmark.png").read_bytes()[:4] == b"\x89PNG"

    with pytest.raises(UserError, match="already holds a benchmark"):
        suite.run_benchmark(out, tasks=["jdg"], algos=["hover"], seeds=2, budget=10, episodes=4)
    with pytest.raises(UserError, match="same --steps"):
        suite.run_benchmark(out, tasks=["jdg"], algos=["hover"], resume=True, budget=20, episodes=4)

    ran = []
    real = suite.run_job
    monkeypatch.setattr(suite, "run_job", lambda job: ran.append(job.key) or real(job))
    data = suite.run_benchmark(
        out, tasks=["jdg"], algos=["hover"], seeds=3, budget=10, episodes=4, resume=True
    )
    assert ran == [("jdg", "reference", "random", 2)]  # only the row not run yet
    assert len(data["rows"]) == 5


def comparable_rows(data: dict) -> list[dict]:
    rows = [{k: v for k, v in row.items() if k != "wall_seconds"} for row in data["rows"]]
    return sorted(rows, key=lambda row: (row["algo"], row["seed"]))


ASKED = {"tasks": ["jdg"], "algos": ["ours"], "seeds": 2, "budget": 100, "episodes": 2}


def test_rows_side_by_side_in_a_pool_are_the_rows_run_one_by_one(tmp_path):
    alone = suite.run_benchmark(tmp_path / "alone", **ASKED)
    pool = suite.run_benchmark(tmp_path / "pool", jobs=2, **ASKED)
    assert len(alone["rows"]) == 5  # ours and random at two seeds, the planner
    assert comparable_rows(pool) == comparable_rows(alone)
    table = (tmp_path / "alone" / "benchmark.md").read_text()
    assert (tmp_path / "pool" / "benchmark.md").read_text() == table


def test_rows_on_ray_are_the_rows_run_one_by_one(tmp_path):
    pytest.importorskip("ray")
    alone = suite.run_benchmark(tmp_path / "alone", **ASKED)
    # The command in a process of its own, so that the local Ray it starts (and whatever Ray
    # leaves in a process after its shutdown) stays out of this test session's process.
    command = [sys.executable, "-m", "ballooncomp", "benchmark", "--out", str(tmp_path / "ray")]
    command += ["--tasks", "jdg", "--algos", "ours", "--seeds", "2", "--steps", "100"]
    command += ["--episodes", "2", "--jobs", "2", "--backend", "ray", "--quiet"]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    ray = json.loads((tmp_path / "ray" / "benchmark.json").read_text())
    assert comparable_rows(ray) == comparable_rows(alone)
    table = (tmp_path / "alone" / "benchmark.md").read_text()
    assert (tmp_path / "ray" / "benchmark.md").read_text() == table


def test_ours_trains_within_the_budget_into_a_run_directory(tmp_path):
    out = tmp_path / "bench"
    data = suite.run_benchmark(out, tasks=["jdg"], algos=["ours"], seeds=1, budget=100, episodes=2)
    ours = next(r for r in data["rows"] if r["algo"] == "ours")
    # the budget is used by the first iteration (512 steps): the trial ends on its first stage
    assert ours["training_steps"] == 512
    assert (out / "runs" / "jdg" / "ours-seed0" / "summary.json").exists()


def test_ours_learns_a_task_as_it_declares(tmp_path):
    from ballooncomp.pilots.scripted import plan_in
    from ballooncomp.train.config import run_config

    # Hare and Hounds declares along_plan on its result: the trial starts along the planner's
    # flight and learns from the result reward; the scenario tested stays the task's own.
    hnh = load_scenario("task:hnh")
    assert hnh.task.params.reward is None
    algorithms.algorithm("ours").train("task:hnh", 100, 0, tmp_path / "hnh")
    config = run_config(tmp_path / "hnh")
    assert config.curriculum.schedule == "along_plan"
    assert [list(a) for a in config.final_scenario.guide.actions] == plan_in(hnh).tolist()
    assert config.final_scenario.task.params.reward == "result"
    # on the result reward, the last stage trains on until the budget
    assert config.curriculum.until == "budget"
    # JDG declares nothing: the vertical speed's curriculum on its sparse reward.
    algorithms.algorithm("ours").train("task:jdg", 100, 0, tmp_path / "jdg")
    config = run_config(tmp_path / "jdg")
    assert config.curriculum.schedule == "fast" and config.final_scenario.guide is None
    assert config.final_scenario.task.params.reward is None
    assert config.curriculum.until == "mastered"
    # 3DT declares ten stages along the plan, on its own (sparse) reward
    algorithms.algorithm("ours").train("task:3dt", 100, 0, tmp_path / "3dt")
    config = run_config(tmp_path / "3dt")
    assert config.curriculum.schedule == "along_plan" and config.curriculum.until == "mastered"
    assert config.curriculum.values == [0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1, 0.0]
    assert config.resolved_ppo().task_action_prior is None
    # SFL declares XDI's learning with a fresh policy that rarely drops its marker
    algorithms.algorithm("ours").train("task:sfl", 100, 0, tmp_path / "sfl")
    config = run_config(tmp_path / "sfl")
    assert config.curriculum.schedule == "along_plan"
    assert config.resolved_ppo().task_action_prior == 0.95
    # XDT declares along_plan; its own default reward is its result: it trains on
    algorithms.algorithm("ours").train("task:xdt", 100, 0, tmp_path / "xdt")
    config = run_config(tmp_path / "xdt")
    assert config.curriculum.schedule == "along_plan" and config.curriculum.until == "budget"
    assert config.final_scenario.task.params.reward is None  # its default, not declared


def test_ours_under_drawn_truths_is_mastered_against_the_oracle(tmp_path):
    from ballooncomp.pilots.episodes import fly_pilot
    from ballooncomp.train.config import run_config
    from ballooncomp.train.runner import derive_seed

    # the forecast condition's scenario, written as the benchmark writes it
    scenario = protocol.condition_scenario("jdg", "forecast")
    source = str(tmp_path / suite.SCENARIOS / "jdg-forecast.json")
    suite.write_condition_scenarios(tmp_path, {source: scenario})
    algorithms.algorithm("ours").train(source, 100, 3, tmp_path / "run")
    config = run_config(tmp_path / "run")
    ppo, curriculum = config.resolved_ppo(), config.curriculum
    assert (ppo.num_envs, ppo.steps_per_iteration, ppo.minibatch_size) == (32, 4096, 512)
    assert curriculum.test.episodes == 30 and curriculum.test.greedy  # the preset's greedy test
    assert curriculum.until == "budget"
    # three quarters of what the oracle lands in on thirty drawn days of the trial's own
    oracle = fly_pilot(scenario, "oracle", 30, seed=derive_seed(3, "oracle bar")).success
    assert 0 < oracle < 1  # the drawn truths allow some landings, not all
    assert curriculum.threshold == pytest.approx(0.75 * oracle)
    # the reference scenario is learned as before
    algorithms.algorithm("ours").train("task:jdg", 100, 3, tmp_path / "reference")
    reference = run_config(tmp_path / "reference")
    assert reference.curriculum.threshold == 0.75 and reference.resolved_ppo().num_envs == 8


def test_where_the_oracle_cannot_fly_ours_keeps_the_presets_threshold(monkeypatch):
    def cannot(*args, **kwargs):
        raise UserError("planning needs one episode")

    scenario = protocol.condition_scenario("jdg", "forecast")
    monkeypatch.setattr("ballooncomp.pilots.episodes.fly_pilot", cannot)
    ppo, curriculum = algorithms.drawn_truths_fields(scenario, 0)
    assert "threshold" not in curriculum and curriculum["until"] == "budget"
    assert ppo == algorithms.DRAWN_TRUTHS_PPO


def test_ours_along_the_plan_without_one_falls_back_to_the_vertical_speed(tmp_path, monkeypatch):
    # A task declaring along_plan whose scenario the planner cannot plan (drawn goals): the
    # vertical speed's curriculum instead, not an error.
    from ballooncomp.task import Learning, registry

    mixture = registry.get_task("mixture")
    monkeypatch.setattr(mixture, "learning", Learning("along_plan"))
    algorithms.algorithm("ours").train("task:mixture", 100, 0, tmp_path / "mixture")
    from ballooncomp.train.config import run_config

    assert run_config(tmp_path / "mixture").curriculum.schedule == "fast"


@dataclass(frozen=True)
class AlwaysUp:
    description: str = "climbs every step"
    seedless: bool = True

    def train(self, source: str, steps: int, seed: int, folder: Path) -> Trained:
        class Pilot:
            def act(self, view, rng):
                return np.ones(len(view.flat), dtype=np.int64)

        return Trained(Pilot(), 0)


def test_a_third_party_algorithm_joins_the_table(tmp_path, monkeypatch):
    monkeypatch.setattr(algorithms, "ALGORITHMS", dict(algorithms.ALGORITHMS))
    register_algorithm("always-up", AlwaysUp())
    data = suite.run_benchmark(
        tmp_path / "b", tasks=["jdg"], algos=["always-up"], seeds=1, budget=1, episodes=2
    )
    up = next(r for r in data["rows"] if r["algo"] == "always-up")
    assert up["success"] == 0.0 and up["mean_result"] is None  # it leaves through the ceiling
    assert "always-up" in (tmp_path / "b" / "benchmark.md").read_text()
    with pytest.raises(ValueError, match="letters, digits"):
        register_algorithm("no spaces", AlwaysUp())


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--algos", "nope"], "unknown algorithm 'nope'"),
        (["--tasks", "nope"], "unknown task 'nope'"),
        (["--tasks", " , "], "--tasks: give one or more names"),
        (["--conditions", "windy"], "--conditions: unknown condition 'windy'"),
        (["--backend", "slurm"], "unknown backend 'slurm'; use local or ray"),
    ],
)
def test_bad_options_are_one_message_and_leave_nothing(tmp_path, arguments, message):
    out = tmp_path / "b"
    result = CliRunner().invoke(app, ["benchmark", "--out", str(out), "--quiet", *arguments])
    assert result.exit_code == 2, result.output
    assert message in result.output and "Traceback" not in result.output
    assert not out.exists()


def test_a_damaged_benchmark_file_is_refused_on_resume(tmp_path):
    out = tmp_path / "b"
    out.mkdir()
    (out / "benchmark.json").write_text('{"rows": "secret text"}')
    result = CliRunner().invoke(
        app, ["benchmark", "--out", str(out), "--resume", "--quiet", "--tasks", "jdg"]
    )
    assert result.exit_code == 2 and "is not a benchmark" in result.output
    assert "secret text" not in result.output


def test_a_mixtures_tasks_are_scored_apart_as_the_tasks_themselves(tmp_path):
    """The mixture draws its task per episode: the planner cannot fly it and the whole has no
    normalised score. Each of its tasks, chosen in every episode, is a row of its own, scored
    as that task: random, the planner and hover fly it as they fly the task itself."""
    out = tmp_path / "b"
    data = suite.run_benchmark(
        out, tasks=["jdg", "hwz", "xdt", "mixture"], algos=["hover"], seeds=1, budget=1, episodes=4
    )
    rows = {(row["task"], row["part"], row["algo"]): row for row in data["rows"]}
    assert "planning needs one episode" in rows["mixture", None, "planner"]["skipped"]
    assert all(rows["mixture", None, algo]["normalised"] is None for algo in ("random", "hover"))
    same = ("success", "mean_result", "score", "normalised")
    for task in ("jdg", "hwz", "xdt"):
        for algo in ("random", "planner", "hover"):
            part, alone = rows["mixture", task, algo], rows[task, None, algo]
            assert [part[k] for k in same] == [alone[k] for k in same], (task, algo)
    assert rows["mixture", "xdt", "planner"]["normalised"] == 1.0
    assert {part for (task, part, _) in rows if task == "mixture"} == {None, "jdg", "hwz", "xdt"}
    flown = load_scenario(str(out / "scenarios" / "mixture-reference-hwz.json"))
    assert flown.task.params.chosen == 1
    table = (out / "benchmark.md").read_text()
    assert "| mixture | — | skipped | — |" in table and "- mixture · planner: planning" in table
    assert "| mixture [jdg] | 0.00 | 1.00 |" in table
    assert "| **mean over tasks** | 0.00 (3 tasks) | 1.00 (3 tasks) |" in table  # the wholes


def test_an_older_file_without_components_gains_them_on_resume(tmp_path):
    out = tmp_path / "b"
    asked = {"tasks": ["mixture"], "algos": ["hover"], "seeds": 1, "budget": 1, "episodes": 2}
    first = suite.run_benchmark(out, **asked)
    stored = json.loads((out / "benchmark.json").read_text())
    stored["rows"] = [  # as a version before components wrote it: wholes, no part field
        {k: v for k, v in row.items() if k != "part"} for row in stored["rows"] if not row["part"]
    ]
    (out / "benchmark.json").write_text(json.dumps(stored))
    again = suite.run_benchmark(out, resume=True, **asked)
    assert comparable_rows(again) == comparable_rows(first)  # each once, none twice
    assert suite.run_benchmark(out, resume=True, **asked)["rows"] == again["rows"]  # all done


def test_a_mixtures_tasks_under_conditions_are_scored_against_their_ceilings(tmp_path):
    """The oracle cannot fly the drawn mixture under forecast (refused when it is made, not at
    its first flight) and plans each task of it; under thermal the planner does."""
    data = suite.run_benchmark(
        tmp_path / "b",
        tasks=["mixture"],
        algos=[],
        seeds=1,
        budget=1,
        episodes=2,
        conditions=["forecast", "thermal"],
    )
    rows = {(row["condition"], row["part"], row["algo"]): row for row in data["rows"]}
    assert "planning needs one episode" in rows["forecast", None, "oracle"]["skipped"]
    for part in ("jdg", "hwz", "xdt"):
        assert rows["forecast", part, "oracle"]["normalised"] == 1.0
        assert rows["thermal", part, "planner"]["normalised"] == 1.0
    thermal = load_scenario(str(tmp_path / "b" / "scenarios" / "mixture-thermal-jdg.json"))
    assert thermal.result_text(0.03) == "0.03 (300 m)"  # the chosen task's unit: a distance


@dataclass
class Counting:
    """Hover, trained once per call: what a learner of the mixture is asked to train on."""

    description: str = "hover, counting its trainings"
    seedless: bool = False
    sources: tuple[str, ...] = ()

    def train(self, source: str, steps: int, seed: int, folder: Path) -> Trained:
        from ballooncomp.pilots.by_name import make_pilot

        self.sources += (source,)
        return Trained(make_pilot("hover", load_scenario(source)), 7)


def test_what_learned_the_mixture_flies_each_of_its_tasks_untrained_again(tmp_path, monkeypatch):
    monkeypatch.setattr(algorithms, "ALGORITHMS", dict(algorithms.ALGORITHMS))
    counting = Counting()
    register_algorithm("counting", counting)
    data = suite.run_benchmark(
        tmp_path / "b", tasks=["mixture"], algos=["counting"], seeds=1, budget=5, episodes=2
    )
    assert counting.sources == ("task:mixture",)  # trained once, on the whole
    mine = [row for row in data["rows"] if row["algo"] == "counting"]
    assert [row["part"] for row in mine] == [None, "jdg", "hwz", "xdt"]
    assert {row["training_steps"] for row in mine} == {7}


@pytest.mark.parametrize(
    "name", ["benchmark.json", "benchmark-conditions.json", "benchmark-catalogue.json"]
)
def test_the_committed_results_are_the_committed_benchmarks_table(name):
    """docs/benchmark.md's results are the tables ``benchmark`` wrote from docs/benchmark.json,
    docs/benchmark-conditions.json and docs/benchmark-catalogue.json (a number edited in one
    alone fails here)."""
    from ballooncomp.benchmark.table import table_markdown

    docs = Path(__file__).parents[2] / "docs"
    data = suite.read_benchmark(docs / name).model_dump()
    table = table_markdown(data).split("\n", 2)[2]  # without its title
    assert table.strip() in (docs / "benchmark.md").read_text()


def test_the_mpc_pilot_and_the_oracle_fly_the_reference_as_the_planner_or_say_why_not(tmp_path):
    """A reference scenario's wind is the briefing: both plan the planner's flight; the MPC
    pilot cannot replan a task whose flight carries state (MDT's marker) and is skipped."""
    data = suite.run_benchmark(
        tmp_path / "b", tasks=["jdg", "mdt"], algos=["mpc", "oracle"], seeds=1, budget=1, episodes=2
    )
    rows = {(row["task"], row["algo"]): row for row in data["rows"]}
    for task in ("jdg", "mdt"):
        assert rows[task, "oracle"]["normalised"] == rows[task, "planner"]["normalised"] == 1.0
    assert rows["jdg", "mpc"]["normalised"] == 1.0
    assert "task 'mdt' carries a flight state" in rows["mdt", "mpc"]["skipped"]


def test_each_condition_flies_its_own_scenario_scored_against_its_ceiling(tmp_path):
    """Under forecast the pilot is shown the briefing while each test episode's truth is drawn
    and the oracle is the score's 1; under thermal a hot-air balloon flies and the planner is;
    each condition's scenario is written into the benchmark folder, as its rows flew it."""
    out = tmp_path / "b"
    data = suite.run_benchmark(
        out,
        tasks=["jdg"],
        algos=["mpc"],
        seeds=1,
        budget=1,
        episodes=4,
        conditions=["forecast", "thermal"],
    )
    rows = {(row["condition"], row["algo"]): row for row in data["rows"]}
    assert set(rows) == {
        ("forecast", "random"),
        ("forecast", "oracle"),
        ("forecast", "mpc"),
        ("thermal", "random"),
        ("thermal", "planner"),
        ("thermal", "mpc"),
    }
    forecast = load_scenario(str(out / "scenarios" / "jdg-forecast.json"))
    assert forecast.wind_observation == "forecast" and forecast.wind_randomization is not None
    thermal = load_scenario(str(out / "scenarios" / "jdg-thermal.json"))
    assert thermal.balloon.kind == "thermal" and thermal.site is not None
    zero, one = rows["forecast", "random"]["score"], rows["forecast", "oracle"]["score"]
    assert rows["forecast", "oracle"]["normalised"] == 1.0
    mpc = rows["forecast", "mpc"]
    assert mpc["normalised"] == pytest.approx((mpc["score"] - zero) / (one - zero))
    assert rows["thermal", "planner"]["normalised"] == 1.0
    assert rows["thermal", "planner"]["success"] == 1.0  # the planner lands the hot-air balloon
    table = (out / "benchmark.md").read_text()
    assert "| jdg · forecast |" in table and "| jdg · thermal |" in table


def test_a_task_that_cannot_fly_a_condition_is_refused_and_leaves_nothing(tmp_path, monkeypatch):
    from ballooncomp.core.errors import ConfigError

    def refused(task, condition, part=None):
        raise ConfigError(["balloon.vertical_speed_range: applies to the kinematic balloon only"])

    monkeypatch.setattr(protocol, "condition_scenario", refused)
    out = tmp_path / "b"
    with pytest.raises(UserError, match="task 'jdg' cannot fly 'thermal': balloon.vertical"):
        suite.run_benchmark(out, tasks=["jdg"], algos=["hover"], conditions=["thermal"])
    assert not out.exists()


@dataclass(frozen=True)
class FleetProbe:
    """Learns nothing; records the balloons it was asked to learn among and flown among."""

    seen: dict
    description: str = "records its fleet"
    seedless: bool = True
    fleets: bool = True

    def train(self, source: str, steps: int, seed: int, folder: Path, balloons: int = 1):
        self.seen["trained among"] = balloons
        seen = self.seen

        class Pilot:
            def act(self, view, rng):
                seen["flown among"] = max(seen.get("flown among", 0), int(view.balloons.max()) + 1)
                return np.ones(len(view.flat), dtype=np.int64)

        return Trained(Pilot(), 0)


def test_the_fleet_flies_eight_balloons_a_world_on_the_rank_reward(tmp_path, monkeypatch):
    """Under fleet a learner trains among eight balloons and is tested among eight, on the
    rank reward; an algorithm that learns one balloon per world (no ``fleets``: SB3's, or one
    written before the flag) has its row skipped, saying why; pilots fly as alone."""
    monkeypatch.setattr(algorithms, "ALGORITHMS", dict(algorithms.ALGORITHMS))
    seen: dict = {}
    register_algorithm("probe", FleetProbe(seen))
    register_algorithm("always-up", AlwaysUp())
    out = tmp_path / "b"
    data = suite.run_benchmark(
        out,
        tasks=["jdg"],
        algos=["probe", "always-up", "sb3", "ours"],
        seeds=1,
        budget=1,
        episodes=16,
        conditions=["fleet"],
    )
    assert seen == {"trained among": 8, "flown among": 8}
    rows = {row["algo"]: row for row in data["rows"]}
    assert rows["probe"]["episodes"] == 16 and rows["probe"]["skipped"] is None
    for name in ("sb3", "always-up"):
        skipped = rows[name]["skipped"]
        assert skipped.startswith(f"{name} learns one balloon per world, not 8 together")
        assert "fleets = True" in skipped  # and how an algorithm flies fleets
    # the planner's flights are its flights alone: every balloon lands in the goal
    assert rows["planner"]["success"] == 1.0 and rows["planner"]["normalised"] == 1.0
    fleet = load_scenario(str(out / "scenarios" / "jdg-fleet.json"))
    assert fleet.task.params.reward == "rank"
    from ballooncomp.train.config import run_config

    ours = run_config(out / "runs" / "jdg-fleet" / "ours-seed0")
    assert ours.balloons == 8
    assert ours.curriculum.until == "budget"  # a rank, made of results, can still be bettered
    assert "| jdg · fleet |" in (out / "benchmark.md").read_text()
    # the figure has bars for what flew, none for an algorithm skipped everywhere
    from ballooncomp.benchmark.table import drawn_algos

    assert drawn_algos(data["rows"], ["jdg · fleet"]) == ["planner", "probe", "ours"]
