"""Damaged, partial, foreign and malicious run directories: one message, exit code 2, nothing
changed on disk, and never code run from a file."""

from __future__ import annotations

import json
import os
import pathlib
import stat
import subprocess
import sys
import time

import pytest
import torch

from ballooncomp.train import rundir

from .conftest import TINY, refused, run_cli, snapshot


class Planted:
    """Pickled, it would create a marker file when unpickled: what a malicious file does."""

    def __init__(self, marker: pathlib.Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (pathlib.Path.touch, (self.marker,))


# ------------------------------------------------------------------- code in a file
def test_a_malicious_checkpoint_is_refused_unread(finished_run, copy_of, tmp_path):
    run = copy_of(finished_run)
    marker = tmp_path / "pwned"
    torch.save({"weights": Planted(marker)}, rundir.checkpoint_path(run, 2))
    before = snapshot(run)
    for command in (("eval", run), ("render", run, "--out", tmp_path / "f.png")):
        refused(run_cli(*command), "version-02.pt", "refused unread")
    assert not marker.exists()
    assert snapshot(run) == before


def test_a_malicious_resume_state_is_refused_unread(interrupted_run, copy_of, tmp_path):
    run = copy_of(interrupted_run)
    marker = tmp_path / "pwned"
    name = rundir.read_mapping(run / rundir.STATE)["tensors"]
    torch.save({"agent": Planted(marker)}, run / name)
    before = snapshot(run)
    refused(run_cli("train", "--out", run, "--resume", "--quiet"), name, "refused unread")
    assert not marker.exists()
    assert snapshot(run) == before


def test_a_resume_state_is_json_and_tensors_only(interrupted_run):
    files = sorted(path.name for path in interrupted_run.iterdir())
    assert rundir.STATE in files and not any(name.endswith(".pkl") for name in files)
    json.loads((interrupted_run / rundir.STATE).read_text())  # plain JSON
    name = rundir.read_mapping(interrupted_run / rundir.STATE)["tensors"]
    torch.load(interrupted_run / name, weights_only=True)  # loads with the safe unpickler


# ------------------------------------------------------------------ damaged files
def truncate(path: pathlib.Path) -> None:
    path.write_bytes(path.read_bytes()[: max(1, path.stat().st_size // 3)])


def garbage(path: pathlib.Path) -> None:
    path.write_bytes(os.urandom(300))


@pytest.mark.parametrize(
    ("damage", "message"),
    [(truncate, "not a readable checkpoint"), (garbage, "not a readable checkpoint")],
)
def test_a_damaged_checkpoint_is_one_message(finished_run, copy_of, tmp_path, damage, message):
    run = copy_of(finished_run)
    damage(rundir.checkpoint_path(run, 2))
    before = snapshot(run)
    refused(run_cli("eval", run), "version-02.pt", message)
    refused(run_cli("render", run, "--version", 2, "--out", tmp_path / "f.png"), message)
    assert snapshot(run) == before


def test_a_checkpoint_missing_its_keys_is_one_message(finished_run, copy_of):
    run = copy_of(finished_run)
    checkpoint = torch.load(rundir.checkpoint_path(run, 2), weights_only=True)
    del checkpoint["agent"]
    torch.save(checkpoint, rundir.checkpoint_path(run, 2))
    refused(run_cli("eval", run), "not a ballooncomp checkpoint", "lacks agent")


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("", "must hold a mapping"),
        ("{{{ not yaml", "is not valid YAML"),
        ("seed: 1\nseed: 2\n", "given twice"),
        ("- 1\n- 2\n", "must hold a mapping"),
        ("scenario: nowhere.yaml\n", "config.yaml"),
    ],
)
def test_a_damaged_config_is_one_message(finished_run, copy_of, content, message):
    run = copy_of(finished_run)
    (run / rundir.CONFIG).write_text(content)
    before = snapshot(run)
    refused(run_cli("eval", run), message)
    refused(run_cli("train", "--out", run, "--resume", "--quiet"), message)
    assert snapshot(run) == before


@pytest.mark.parametrize("content", ["", "{not json", json.dumps({"tasks": "three"}), "[]"])
def test_a_damaged_summary_is_one_message(finished_run, copy_of, content):
    run = copy_of(finished_run)
    (run / rundir.SUMMARY).write_text(content)
    before = snapshot(run)
    refused(run_cli("train", "--out", run, "--resume", "--quiet"), "summary.json")
    assert snapshot(run) == before


def test_a_run_of_another_format_version_is_refused(finished_run, copy_of):
    run = copy_of(finished_run)
    rundir.write_json(run / rundir.MARKER, {"format": rundir.FORMAT, "version": 99})
    refused(run_cli("eval", run), "format version 99", f"reads version {rundir.VERSION}")
    (run / rundir.MARKER).unlink()
    refused(run_cli("eval", run), "older than format version")


@pytest.mark.parametrize("damage", [truncate, garbage])
def test_a_damaged_resume_state_is_refused_before_anything_changes(
    interrupted_run, copy_of, damage
):
    run = copy_of(interrupted_run)
    name = rundir.read_mapping(run / rundir.STATE)["tensors"]
    damage(run / name)
    before = snapshot(run)
    refused(run_cli("train", "--out", run, "--resume", "--quiet"), name)
    assert snapshot(run) == before


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda state: state.update(phase="flying"), "phase"),
        (lambda state: state.update(version=7), "version"),
        (lambda state: state.pop("rng"), "rng"),
        (lambda state: state.update(rng={"bit_generator": "MT19937"}), "do not fit this run"),
        (lambda state: state.update(tensors="../../elsewhere.pt"), "names no tensor file"),
    ],
)
def test_a_damaged_state_json_is_refused(interrupted_run, copy_of, change, message):
    run = copy_of(interrupted_run)
    state = json.loads((run / rundir.STATE).read_text())
    change(state)
    (run / rundir.STATE).write_text(json.dumps(state))
    before = snapshot(run)
    refused(run_cli("train", "--out", run, "--resume", "--quiet"), message)
    assert snapshot(run) == before


def test_a_state_of_another_run_is_refused(interrupted_run, copy_of):
    # The saved tensors of a run with another network do not fit this one.
    run = copy_of(interrupted_run)
    other = dict(TINY, ppo={**TINY["ppo"], "hidden": [8]})
    from ballooncomp.train.config import TrainConfig
    from ballooncomp.train.runner import Trial

    donor = run.parent / "donor"
    trial = Trial(TrainConfig(**other), donor)
    trial._save = lambda original=trial._save: (
        original(),
        (_ for _ in ()).throw(KeyboardInterrupt),
    )
    with pytest.raises(KeyboardInterrupt):
        trial.run()
    name = rundir.read_mapping(run / rundir.STATE)["tensors"]
    donor_name = rundir.read_mapping(donor / rundir.STATE)["tensors"]
    (run / name).write_bytes((donor / donor_name).read_bytes())
    before = snapshot(run)
    refused(run_cli("train", "--out", run, "--resume", "--quiet"), "do not fit this run")
    assert snapshot(run) == before


def test_a_cut_log_is_refused_not_padded(interrupted_run, copy_of):
    run = copy_of(interrupted_run)
    (run / rundir.TRAIN).write_text("")
    before = snapshot(run)
    refused(run_cli("train", "--out", run, "--resume", "--quiet"), "train.jsonl", "shorter than")
    assert snapshot(run) == before
    assert (run / rundir.TRAIN).read_bytes() == b""  # not padded with NUL bytes


def test_an_interrupted_run_resumes_to_its_end(interrupted_run, copy_of):
    run = copy_of(interrupted_run)
    result = run_cli("train", "--out", run, "--resume", "--quiet")
    assert result.exit_code == 0, result.output
    assert (run / rundir.SUMMARY).exists() and not (run / rundir.STATE).exists()
    assert not rundir.state_files(run)


# ---------------------------------------------------------------- resume means resume
def test_resume_into_a_folder_without_a_run_is_refused(tmp_path):
    for folder in (tmp_path / "missing", tmp_path):
        before = snapshot(tmp_path)
        refused(
            run_cli("train", "--out", folder, "--resume", "--quiet"),
            "not a run directory" if folder == tmp_path else "not a directory",
        )
        assert snapshot(tmp_path) == before


def test_a_run_with_its_state_but_no_config_is_refused(interrupted_run, copy_of):
    run = copy_of(interrupted_run)
    (run / rundir.CONFIG).unlink()
    before = snapshot(run)
    refused(run_cli("train", "--out", run, "--resume", "--quiet"), "config.yaml")
    assert snapshot(run) == before


# -------------------------------------------------------------------- one writer
def test_a_run_being_written_is_refused_and_a_dead_writers_lock_is_taken_over(tmp_path):
    run = tmp_path / "run"
    config = tmp_path / "slow.json"
    config.write_text(
        json.dumps({**TINY, "curriculum": {**TINY["curriculum"], "max_iterations": 40}})
    )
    command = [
        sys.executable,
        "-m",
        "ballooncomp",
        "train",
        str(config),
        "--quiet",
        "--out",
        str(run),
    ]
    writer = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 60
        while not (run / rundir.LOCK).exists() and time.time() < deadline:
            time.sleep(0.05)
        second = subprocess.run([*command, "--resume"], capture_output=True, text=True)
        assert second.returncode == 2 and f"being written by process {writer.pid}" in second.stderr
    finally:
        writer.kill()
        writer.wait()
    assert (run / rundir.LOCK).exists()  # a killed writer leaves its lock ...
    resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr  # ... which the next one takes over
    assert not (run / rundir.LOCK).exists()


def test_files_are_readable_by_others_as_ordinary_files_are(finished_run):
    mask = os.umask(0)
    os.umask(mask)
    for path in (
        finished_run / rundir.CONFIG,
        finished_run / rundir.SUMMARY,
        rundir.checkpoint_path(finished_run, 1),
    ):
        mode = stat.S_IMODE(path.stat().st_mode)
        assert mode == 0o666 & ~mask, (path.name, oct(mode))


# ------------------------------------------------------------------ reproductions
def test_a_damaged_reproduction_is_one_message(tmp_path):
    root = tmp_path / "reproduction"
    root.mkdir()
    (root / "reproduction.json").write_text("{not json")
    before = snapshot(root)
    refused(run_cli("report", root, "--quiet"), "reproduction.json", "not valid JSON")
    refused(run_cli("reproduce", "--out", root, "--resume", "--quiet"), "reproduction.json")
    assert snapshot(root) == before
    (root / "reproduction.json").write_text(json.dumps({"presets": "paper"}))
    refused(run_cli("report", root, "--quiet"), "not a reproduction manifest")
