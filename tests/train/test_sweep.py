"""Reproductions: many trials in a process pool or on Ray, resumable."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ballooncomp.core.errors import UserError
from ballooncomp.train import rundir
from ballooncomp.train.summary import RunSummary
from ballooncomp.train.sweep import MANIFEST, plan, reproduce

TINY = {
    "ppo.steps_per_iteration": 200,
    "ppo.epochs": 2,
    "curriculum.max_iterations": 2,
    "curriculum.test.steps": 400,
    "curriculum.test.envs": 4,
}


def comparable(summary) -> dict:
    return summary.model_dump(exclude={"wall_seconds", "finished_at"})


def test_the_plan_gives_each_trial_its_seed_and_directory(tmp_path):
    jobs = plan(tmp_path, ["paper", "fast"], ["fast", "adaptive"], 3, seed=10)
    assert len(jobs) == 12
    assert [j.seed for j in jobs[:3]] == [10, 11, 12]
    assert jobs[4].out.endswith("paper/adaptive/trial-01")
    with pytest.raises(UserError, match="unknown experiment 'fastest'"):
        plan(tmp_path, ["paper"], ["fastest"], 1, 0)


def test_ray_gives_the_same_summaries_as_the_local_pool(tmp_path):
    pytest.importorskip("ray")
    local = reproduce(
        tmp_path / "local", experiments=["two_steps"], trials=2, jobs=2, overrides=TINY
    )
    # The command in a process of its own, so that the local Ray it starts (and whatever Ray
    # leaves in a process after its shutdown) stays out of this test session's process.
    out = tmp_path / "ray"
    command = [sys.executable, "-m", "ballooncomp", "reproduce", "--out", str(out), "--quiet"]
    command += ["--experiments", "two_steps", "--trials", "2", "--jobs", "2", "--backend", "ray"]
    for key, value in TINY.items():
        command += ["--set", f"{key}={value}"]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    remote = [
        RunSummary.read(out / "paper" / "two_steps" / f"trial-{n:02d}" / rundir.SUMMARY)
        for n in range(2)
    ]
    assert [comparable(s) for s in local] == [comparable(s) for s in remote]


def processes_writing_to(out: Path) -> list[int]:
    """Live processes with ``out`` on their command line (Linux's /proc; none elsewhere)."""
    found = []
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            command = (entry / "cmdline").read_bytes()
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if str(out).encode() in command and state != "Z":
            found.append(int(entry.name))
    return found


def test_an_interrupted_reproduction_resumes_and_loses_no_finished_trial(tmp_path):
    out = tmp_path / "reproduction"
    command = [
        sys.executable,
        "-m",
        "ballooncomp",
        "reproduce",
        "--out",
        str(out),
        "--trials",
        "3",
        "--experiments",
        "from_scratch",
        "--jobs",
        "1",
        "--quiet",
    ]
    for key, value in TINY.items():
        command += ["--set", f"{key}={value}"]
    # Killed at an exact instant (no timer): as trial 1 begins, its config.yaml written and its
    # run.json not yet, after trial 0 has ended.
    killed = subprocess.run(
        command, env={**os.environ, rundir.KILL_AT: "config:2"}, capture_output=True, text=True
    )
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    first = out / "paper" / "from_scratch" / "trial-00" / rundir.SUMMARY
    assert first.exists()
    assert not (out / "paper" / "from_scratch" / "trial-01" / rundir.MARKER).exists()
    # its pool worker does not outlive it (no trial running on, unseen)
    deadline = time.time() + 60
    while processes_writing_to(out) and time.time() < deadline:
        time.sleep(0.05)
    assert not processes_writing_to(out)
    kept = first.read_text(), first.stat().st_mtime_ns
    resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert (first.read_text(), first.stat().st_mtime_ns) == kept  # not run again
    clean = reproduce(
        tmp_path / "clean", experiments=["from_scratch"], trials=3, jobs=1, overrides=TINY
    )
    resumed = [
        RunSummary.read(out / "paper" / "from_scratch" / f"trial-{n:02d}" / rundir.SUMMARY)
        for n in range(3)
    ]
    assert [comparable(s) for s in resumed] == [comparable(s) for s in clean]


def test_an_existing_reproduction_needs_resume(tmp_path):
    reproduce(tmp_path / "r", experiments=["from_scratch"], trials=1, jobs=1, overrides=TINY)
    with pytest.raises(UserError, match="--resume"):
        reproduce(tmp_path / "r", experiments=["from_scratch"], trials=1, jobs=1, overrides=TINY)


def test_resume_takes_the_reproductions_settings_and_refuses_others(tmp_path):
    root = tmp_path / "r"
    first = reproduce(root, experiments=["from_scratch"], trials=1, jobs=1, overrides=TINY)
    manifest = (root / MANIFEST).read_bytes()
    # Nothing given: the reproduction's own settings, not the defaults (10 trials of six curricula).
    assert reproduce(root, resume=True, jobs=1) == first
    with pytest.raises(UserError) as error:
        reproduce(root, resume=True, seed=5, trials=2, jobs=1)
    message = str(error.value)
    assert "seed: it has 0, this asks for 5" in message and "trials: it has 1" in message
    assert "choose another --out" in message
    assert (root / MANIFEST).read_bytes() == manifest
    assert not (root / "paper" / "from_scratch" / "trial-01").exists()


def test_the_reproduce_command_resumes_with_the_stored_settings(tmp_path):
    from typer.testing import CliRunner

    from ballooncomp.cli import app

    root = tmp_path / "r"
    reproduce(root, experiments=["from_scratch"], trials=1, jobs=1, overrides=TINY)
    cli = CliRunner()
    resumed = cli.invoke(app, ["reproduce", "--out", str(root), "--resume", "--quiet"])
    assert resumed.exit_code == 0 and "1 trials in" in resumed.output, resumed.output
    refused = cli.invoke(
        app, ["reproduce", "--out", str(root), "--resume", "--quiet", "--preset", "fast"]
    )
    assert refused.exit_code == 2 and "Traceback" not in refused.output
    assert "presets: it has ['paper'], this asks for ['fast']" in refused.output
