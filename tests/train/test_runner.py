"""Trials: run directories, learning, determinism, and resuming after SIGKILL."""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from ballooncomp.train import rundir
from ballooncomp.train.config import TrainConfig, load_train_config
from ballooncomp.train.evaluate import evaluate_run, load_policy
from ballooncomp.train.runner import RunExistsError, Trial
from ballooncomp.train.summary import RunSummary

from .conftest import FAST_SHORT, interrupt_and_resume

# A short trial: the paper's PPO with 250-step iterations, three fast-curriculum tasks.
SHORT = {
    "preset": "paper",
    "ppo": {"steps_per_iteration": 250, "epochs": 4},
    "curriculum": {
        "schedule": "custom",
        "values": [0.25, 0.125, 0.0833],
        "max_iterations": 4,
        "test": {"steps": 1000, "envs": 10},
    },
    "seed": 5,
}


def comparable(summary: RunSummary) -> dict:
    return summary.model_dump(exclude={"wall_seconds", "finished_at"})


def test_a_trial_writes_its_run_directory(tmp_path):
    summary = Trial(TrainConfig(**SHORT), tmp_path / "run").run()
    run = tmp_path / "run"
    for name in (rundir.CONFIG, rundir.TRAIN, rundir.TEST, rundir.SUMMARY):
        assert (run / name).exists(), name
    assert not (run / rundir.STATE).exists()  # removed once the trial ended
    assert summary == RunSummary.read(run / rundir.SUMMARY)
    assert summary.tasks == 3
    assert summary.training_steps == sum(t.iterations for t in summary.task_list) * 250
    episodes = rundir.read_jsonl(run / rundir.TRAIN)
    assert set(episodes[0]) == {
        "trial",
        "task",
        "iteration",
        "episode",
        "reward",
        "success",
        "steps",
        "total_steps",
    }
    assert [e["episode"] for e in episodes] == list(range(1, len(episodes) + 1))
    tests = rundir.read_jsonl(run / rundir.TEST)
    assert {t["kind"] for t in tests} == {"task", "final"}
    # One checkpoint per agent version, loadable with weights_only=True.
    assert rundir.versions(run) == [1, 2, 3]
    _policy, checkpoint = load_policy(run, 2)
    assert checkpoint["task"] == 2 and checkpoint["value"] == 0.125
    report = evaluate_run(run, version=1, episodes=20, seed=1)
    assert report["stochastic"].episodes == report["greedy"].episodes == 20
    config = rundir.read_mapping(run / rundir.CONFIG)
    assert config["ppo"]["minibatch_size"] == 32 and config["scenario"]["task"]["id"] == "jdg"


def test_the_same_seed_gives_the_same_trial(tmp_path):
    first = Trial(TrainConfig(**SHORT), tmp_path / "a").run()
    second = Trial(TrainConfig(**SHORT), tmp_path / "b").run()
    assert comparable(first) == comparable(second)
    for name in (rundir.TRAIN, rundir.TEST):
        assert (tmp_path / "a" / name).read_text() == (tmp_path / "b" / name).read_text()


def test_ppo_masters_the_fast_task_within_a_small_budget(tmp_path):
    config = TrainConfig(
        preset="paper",
        curriculum={"schedule": "custom", "values": [0.25], "max_iterations": 40},
        seed=0,
    )
    summary = Trial(config, tmp_path / "run").run()
    assert summary.solved, summary.task_list
    assert summary.final_success >= 0.75 and summary.final_test_reward == summary.final_success


def test_an_existing_run_is_not_overwritten(tmp_path):
    Trial(
        TrainConfig(
            **{
                **SHORT,
                "curriculum": {**SHORT["curriculum"], "values": [0.25], "max_iterations": 1},
            }
        ),
        tmp_path / "run",
    ).run()
    with pytest.raises(RunExistsError, match="--resume"):
        Trial(TrainConfig(**SHORT), tmp_path / "run").run()


def test_resume_after_sigkill_ends_as_an_uninterrupted_run(tmp_path):
    config_file = tmp_path / "short.json"
    # Not mastered (threshold 1, which these short tasks do not reach): every task runs its 4
    # iterations, 14 tests in all.
    config_file.write_text(
        json.dumps({**SHORT, "curriculum": {**SHORT["curriculum"], "threshold": 1.0}})
    )
    command = [sys.executable, "-m", "ballooncomp", "train", str(config_file), "--quiet"]
    tensorboard = importlib.util.find_spec("tensorboard") is not None

    def logging_to(run: Path) -> list[str]:
        return ["--out", str(run), *(["--tensorboard", str(run) + "-tb"] if tensorboard else [])]

    reference = tmp_path / "reference"
    subprocess.run([*command, *logging_to(reference)], check=True, capture_output=True)

    killed = tmp_path / "killed"
    # Killed in the middle at an exact instant (no timer): its fifth unit of work logged (five
    # tests), its state not yet saved.
    process = subprocess.run(
        [*command, *logging_to(killed)],
        env={**os.environ, rundir.KILL_AT: "unit:5"},
        capture_output=True,
        text=True,
    )
    assert process.returncode == -signal.SIGKILL, process.stderr
    assert len((killed / rundir.TEST).read_text().splitlines()) == 5
    resumed = subprocess.run(
        [*command, *logging_to(killed), "--resume"], capture_output=True, text=True
    )
    assert resumed.returncode == 0, resumed.stderr
    assert comparable(RunSummary.read(killed / rundir.SUMMARY)) == comparable(
        RunSummary.read(reference / rundir.SUMMARY)
    )
    for name in (rundir.TRAIN, rundir.TEST):
        assert (killed / name).read_text() == (reference / name).read_text()
    assert rundir.versions(killed) == rundir.versions(reference)
    if tensorboard:  # the scalars too: none lost, none twice
        assert scalars(str(killed) + "-tb") == scalars(str(reference) + "-tb")


def scalars(logs: str) -> dict[str, list[tuple[int, float]]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(logs)
    events.Reload()
    return {
        tag: [(event.step, event.value) for event in events.Scalars(tag)]
        for tag in ("test/success", "curriculum/task", "train/episodes")
    }


def test_a_fast_preset_trial_resumes_as_an_uninterrupted_one(tmp_path):
    # The fast preset collects from 8 environments whose episodes run on across iterations,
    # normalises advantages and starts from orthogonal weights: a trial stopped in the middle
    # of a task and resumed must still end exactly as one that ran through.
    short = FAST_SHORT
    assert TrainConfig(**short).resolved_ppo().num_envs == 8
    reference = Trial(TrainConfig(**short), tmp_path / "reference").run()
    assert reference.task_list[0].iterations == 3  # stopped within it, episodes in flight

    resumed = interrupt_and_resume(short, tmp_path / "run", task=1, iteration=2)
    assert comparable(resumed) == comparable(reference)
    for name in (rundir.TRAIN, rundir.TEST):
        assert (tmp_path / "run" / name).read_text() == (tmp_path / "reference" / name).read_text()


def test_not_a_run_directory(tmp_path):
    with pytest.raises(rundir.RunDirectoryError, match="not a run directory"):
        load_policy(Path(tmp_path))


def test_training_episodes_record_the_step_they_ended_at(tmp_path):
    Trial(TrainConfig(**SHORT), tmp_path / "run").run()
    episodes = rundir.read_jsonl(tmp_path / "run" / rundir.TRAIN)
    totals = [e["total_steps"] for e in episodes]
    assert totals == sorted(totals) and len(set(totals)) > len(totals) // 2
    # Within an iteration's 250 steps, each at most its iteration's end.
    assert all(t <= e["iteration"] * 250 + 250 * 8 for t, e in zip(totals, episodes, strict=True))


def test_what_the_machine_lacks_is_refused_before_anything_is_written(tmp_path, monkeypatch):
    from ballooncomp.core.errors import UserError

    monkeypatch.setattr("torch.cuda.is_available", lambda: False)
    with pytest.raises(UserError, match="no CUDA device"):
        Trial(TrainConfig(**SHORT, device="cuda"), tmp_path / "gpu").run()
    assert not (tmp_path / "gpu").exists()

    monkeypatch.setitem(sys.modules, "torch.utils.tensorboard", None)  # the extra is missing
    with pytest.raises(UserError, match=r"needs the \[tensorboard\] extra"):
        Trial(TrainConfig(**SHORT), tmp_path / "tb", tensorboard=tmp_path / "logs").run()
    assert not (tmp_path / "tb").exists()  # so the same command works once it is installed


def test_a_run_resumes_only_with_its_own_settings(tmp_path):
    one_task = {
        **SHORT,
        "curriculum": {**SHORT["curriculum"], "values": [0.25], "max_iterations": 1},
    }
    out = tmp_path / "run"
    summary = Trial(TrainConfig(**one_task), out).run()
    # The stored config, loaded again, is the same run; the preset's own value is no change.
    same = load_train_config(out / rundir.CONFIG)
    assert Trial(same, out).run(resume=True) == summary
    assert Trial(TrainConfig(**one_task, balloons=1), out).run(resume=True) == summary
    other = {**one_task, "ppo": {**one_task["ppo"], "learning_rate": 0.001}}
    with pytest.raises(
        RunExistsError, match="ppo.learning_rate: the run has 0.00025, this asks for 0.001"
    ):
        Trial(TrainConfig(**other), out).run(resume=True)


def test_the_network_is_config_and_any_one_trains_evaluates_and_reloads(tmp_path):
    ppo = {**SHORT["ppo"], "hidden": [16, 16], "activation": "tanh", "shared_network": True}
    one_task = {
        **SHORT,
        "ppo": ppo,
        "curriculum": {**SHORT["curriculum"], "values": [0.25], "max_iterations": 2},
    }
    Trial(TrainConfig(**one_task), tmp_path / "run").run()
    policy, checkpoint = load_policy(tmp_path / "run")
    assert checkpoint["agent"]["hidden"] == [16, 16] and checkpoint["agent"]["shared_network"]
    report = evaluate_run(tmp_path / "run", episodes=5)
    assert report["greedy"].episodes == 5 and policy.layers[0][0].shape == (67, 16)


def test_a_flat_observation_scenario_trains_as_the_dict_one(tmp_path):
    # The trainer flattens the Dict in the documented order: the flat mode is the same vector.
    from ballooncomp.scenario.builtin import builtin

    one_task = {
        **SHORT,
        "curriculum": {**SHORT["curriculum"], "values": [0.25], "max_iterations": 2},
    }
    flat = {**one_task, "scenario": {**builtin("paper"), "observation": "flat"}}
    first = Trial(TrainConfig(**one_task), tmp_path / "dict").run()
    second = Trial(TrainConfig(**flat), tmp_path / "flat").run()
    assert comparable(first) == comparable(second)


def test_a_trial_budget_ends_it_on_the_task_it_reached(tmp_path):
    """curriculum.total_steps: once the trial's training steps reach it, the final tests run
    on the best agent of the task reached (here the first of ten, after two iterations)."""
    config = load_train_config({"preset": "fast", "seed": 0, "curriculum": {"total_steps": 600}})
    summary = Trial(config, tmp_path / "run").run()
    assert summary.training_steps == 2 * 512 and summary.tasks == 1
    assert not summary.solved
    assert (tmp_path / "run" / "checkpoints" / "version-01.pt").exists()


def test_a_trial_its_budget_ended_resumes_from_its_final_tests(tmp_path, monkeypatch):
    config = {"preset": "fast", "seed": 0, "curriculum": {"total_steps": 600}}
    final = Trial._final

    class Stop(Exception):
        pass

    def stop_once(self):
        monkeypatch.setattr(Trial, "_final", final)
        raise Stop  # killed with the final tests to run, the last task unfinished

    monkeypatch.setattr(Trial, "_final", stop_once)
    with pytest.raises(Stop):
        Trial(load_train_config(config), tmp_path / "run").run()
    summary = Trial(load_train_config(config), tmp_path / "run").run(resume=True)
    assert summary.training_steps == 1024 and summary.tasks == 1


def test_a_trial_budget_is_for_fixed_curricula(tmp_path):
    from ballooncomp.core.errors import ConfigError

    with pytest.raises(ConfigError, match="total_steps: the adaptive schedule ends"):
        load_train_config({"curriculum": {"schedule": "adaptive", "total_steps": 600}})


#: one fast task, mastered by any test (threshold 0), at most two iterations of 128 steps;
#: the trial's budget: five iterations
MASTERED_AT_ONCE = {
    **FAST_SHORT,
    "curriculum": {
        **FAST_SHORT["curriculum"],
        "values": [0.25],
        "threshold": 0.0,
        "max_iterations": 2,
        "total_steps": 5 * 128,
    },
}


def _until(until: str) -> dict:
    return {**MASTERED_AT_ONCE, "curriculum": {**MASTERED_AT_ONCE["curriculum"], "until": until}}


def test_the_last_task_trains_on_until_the_trials_budget(tmp_path):
    mastered = Trial(TrainConfig(**_until("mastered")), tmp_path / "mastered").run()
    assert [t.iterations for t in mastered.task_list] == [1]  # mastered by its first test
    budget = Trial(TrainConfig(**_until("budget")), tmp_path / "budget").run()
    # on past its mastery and its max_iterations, until total_steps
    assert [t.iterations for t in budget.task_list] == [5]
    assert budget.training_steps == 5 * 128 and budget.task_list[0].mastered
    # only the last task trains on: the one before moves on once mastered
    two = _until("budget")
    two["curriculum"] = {**two["curriculum"], "values": [0.25, 0.125]}
    summary = Trial(TrainConfig(**two), tmp_path / "two").run()
    assert [t.iterations for t in summary.task_list] == [1, 4]


def test_a_run_at_the_default_until_records_no_until_and_resumes_as_one_made_before_it():
    # a run made before `until` existed has none in its run.json: the same as one made now
    assert "until" not in load_train_config({}).as_run()["curriculum"]
    budget = load_train_config({"curriculum": {"until": "budget", "total_steps": 1000}})
    assert budget.as_run()["curriculum"]["until"] == "budget"
    assert load_train_config(budget.as_run()).as_run() == budget.as_run()


@pytest.mark.parametrize(
    ("tests", "best"),
    [
        ([(0.5, 1.0), (0.5, 3.0), (0.5, 2.0)], 2),  # a tie of success: the higher reward
        ([(0.5, 9.0), (1.0, 1.0), (1.0, 1.0)], 2),  # success first; the first among equals
        ([(1.0, 1.0), (0.5, 9.0), (1.0, 2.0)], 3),
    ],
)
def test_the_best_version_is_the_best_success_then_the_best_test_reward(
    tmp_path, monkeypatch, tests, best
):
    from ballooncomp.train.evaluate import TestResult

    scripted = iter(tests)
    test = Trial._test

    def scripted_test(self, value, kind, *keys, **options):
        if kind != "task":
            return test(self, value, kind, *keys, **options)
        success, reward = next(scripted)
        return TestResult(success, reward, 4, int(4 * success), 10.0, 10, 10)

    monkeypatch.setattr(Trial, "_test", scripted_test)
    config = _until("budget")
    config["curriculum"] = {**config["curriculum"], "total_steps": len(tests) * 128}
    summary = Trial(TrainConfig(**config), tmp_path / "run").run()
    task = summary.task_list[0]
    assert task.best_iteration == best
    assert (task.best_success, task.best_reward) == tests[best - 1]
    # the final agent is that version's: its checkpoint was written at that iteration
    saved = rundir.load_checkpoint(rundir.checkpoint_path(tmp_path / "run", 1))
    assert saved["iteration"] == best


@pytest.mark.parametrize("task", [1, 2])
def test_a_trial_training_on_after_mastery_resumes_as_an_uninterrupted_one(tmp_path, task):
    config = _until("budget")
    config["curriculum"] = {**config["curriculum"], "values": [0.25, 0.125]}
    whole = Trial(TrainConfig(**config), tmp_path / "whole").run()
    # interrupted on a mastered task: the one before the last, or the last training on
    resumed = interrupt_and_resume(config, tmp_path / "resumed", task=task, iteration=1)
    assert comparable(resumed) == comparable(whole)


def test_training_on_until_the_budget_is_for_fixed_curricula():
    from ballooncomp.core.errors import ConfigError

    with pytest.raises(ConfigError, match="until: the adaptive schedule has no last task"):
        load_train_config({"curriculum": {"schedule": "adaptive", "until": "budget"}})
    with pytest.raises(ConfigError, match="until"):
        load_train_config({"curriculum": {"until": "forever"}})
    with pytest.raises(ConfigError, match="until: until budget .* give total_steps"):
        load_train_config({"curriculum": {"until": "budget"}})
