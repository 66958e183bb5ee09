"""Run directories: what a trial writes, read back validated, and never a file that runs code.

A run directory holds::

    run.json             what the folder is: {"format": "ballooncomp run", "version": 1}
    config.yaml          the resolved training configuration (scenario included)
    train.jsonl          one line per training episode
    test.jsonl           one line per test
    checkpoints/         version-KK.pt: the best agent of task KK (tensors and plain data)
    summary.json         the trial's result, written when it ends
    flight.png           (`ballooncomp train`) the final agent's greedy flight beside the
                         planner's shortest
    state.json           while it runs: counters, tasks, generator states, file offsets ...
    state-NNNNNN.pt      ... and the tensors (weights, optimizer, torch's generator, the
                         episodes in flight) that state.json names
    .lock                while a process writes the run: its pid

Nothing here is unpickled: JSON and YAML are parsed by safe readers within size limits
(:mod:`ballooncomp.core.files`), and tensors are read with ``torch.load(weights_only=True)``,
which refuses any object but tensors and plain data. Every file is validated on read; any
problem — missing, truncated, garbage, another version, foreign or malicious content — is one
:class:`RunDirectoryError` naming the file, what is wrong and what to do, and nothing on disk is
changed by finding it. Files are replaced atomically (written beside, then renamed), so an
interrupted run never leaves a half-written file; JSON lines are appended, and cut back on
resume to the length recorded with the last saved state.
"""

from __future__ import annotations

import io
import json
import os
import pickle
import re
import warnings
from pathlib import Path
from typing import Any

import torch
import yaml

from ballooncomp.core.errors import ConfigError, UserError
from ballooncomp.core.files import atomic_write, read_config_file, read_json_lines

MARKER, CONFIG, TRAIN, TEST, SUMMARY, STATE = (
    "run.json",
    "config.yaml",
    "train.jsonl",
    "test.jsonl",
    "summary.json",
    "state.json",
)
CHECKPOINTS, LOCK = "checkpoints", ".lock"
FLIGHT = "flight.png"  # `ballooncomp train`'s figure: the final agent's flight and the planner's
FORMAT = "ballooncomp run"
VERSION = 1
_TENSORS = re.compile(r"state-\d{6}\.pt")


class RunDirectoryError(UserError):
    """A path that is not (or not yet, or no longer) a readable run directory."""


# ----------------------------------------------------------------------- plain files
def write_json(path: Path, data: Any) -> None:
    atomic_write(path, (json.dumps(data, indent=2) + "\n").encode())


def write_yaml(path: Path, data: Any) -> None:
    atomic_write(path, yaml.safe_dump(data, sort_keys=False).encode())


def read_mapping(path: Path) -> dict[str, Any]:
    """A YAML or JSON file holding a mapping, read safely; problems are a RunDirectoryError."""
    try:
        data = read_config_file(path, what="run file")
    except ConfigError as error:
        raise RunDirectoryError(f"{'; '.join(error.problems)}{_FIX}") from None
    if not isinstance(data, dict):
        raise RunDirectoryError(f"{path} holds {type(data).__name__}, not a mapping{_FIX}")
    return data


def read_jsonl(path: Path) -> list[dict[str, Any]]:
    """The rows of a JSON-lines log (none if it does not exist); a damaged line is named."""
    if not Path(path).exists():
        return []
    try:
        return read_json_lines(path)
    except ConfigError as error:
        raise RunDirectoryError(f"{'; '.join(error.problems)}{_FIX}") from None


_FIX = " (the run directory is damaged or was not written by ballooncomp)"


# --------------------------------------------------------------------- the directory
def write_marker(run: Path) -> None:
    write_json(run / MARKER, {"format": FORMAT, "version": VERSION})


def require_run(run: Path) -> Path:
    """``run`` if it is a readable run directory of this version, else a RunDirectoryError."""
    run = Path(run)
    if not run.is_dir():
        raise RunDirectoryError(
            f"{run} is not a directory; give a run directory made by `ballooncomp train`"
        )
    if not (run / MARKER).exists():
        if (run / CONFIG).exists():
            raise RunDirectoryError(
                f"{run} has no {MARKER}: it was made by a ballooncomp older than format "
                f"version {VERSION}, which this one cannot read; train it again"
            )
        raise RunDirectoryError(
            f"{run} is not a run directory (no {MARKER}); give one made by `ballooncomp train`"
        )
    marker = read_mapping(run / MARKER)
    if marker.get("format") != FORMAT or not isinstance(marker.get("version"), int):
        raise RunDirectoryError(f"{run / MARKER} does not describe a ballooncomp run{_FIX}")
    if marker["version"] != VERSION:
        raise RunDirectoryError(
            f"{run} is a run of format version {marker['version']}; this ballooncomp reads "
            f"version {VERSION}: use the ballooncomp that made it, or train it again"
        )
    if not (run / CONFIG).exists():
        raise RunDirectoryError(f"{run} has no {CONFIG}{_FIX}")
    return run


def read_run_config(run: Path) -> dict[str, Any]:
    """The run's config.yaml as data (the caller validates it as a training config)."""
    return read_mapping(require_run(run) / CONFIG)


class JsonLines:
    """An append-only JSON-lines file whose length is recorded with each saved state."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.path.touch(exist_ok=True)

    def append(self, rows: list[dict]) -> None:
        if not rows:
            return
        with self.path.open("a", encoding="utf-8") as stream:
            stream.write("".join(json.dumps(row) + "\n" for row in rows))
            stream.flush()
            os.fsync(stream.fileno())

    def size(self) -> int:
        return self.path.stat().st_size

    def check(self, size: int) -> None:
        """A RunDirectoryError if the file is shorter than ``size`` (what a state recorded)."""
        if self.size() < size:
            raise RunDirectoryError(
                f"{self.path} is {self.size()} bytes, shorter than the {size} its saved state "
                f"recorded: it was cut or replaced; the run cannot be resumed as it was"
            )

    def truncate(self, size: int) -> None:
        """Cut the file back to ``size`` bytes: drop lines written after the last saved state."""
        with self.path.open("r+b") as stream:
            stream.truncate(size)


# ---------------------------------------------------------------------- checkpoints
CHECKPOINT_KEYS = ("weights", "agent", "task", "value", "iteration", "test_success", "scenario")


def checkpoint_path(run: Path, version: int) -> Path:
    return run / CHECKPOINTS / f"version-{version:02d}.pt"


def versions(run: Path) -> list[int]:
    """The agent versions saved in a run directory, sorted (other files are ignored)."""
    found = (
        re.fullmatch(r"version-(\d+)\.pt", path.name) for path in (run / CHECKPOINTS).glob("*.pt")
    )
    return sorted(int(match.group(1)) for match in found if match)


def save_checkpoint(path: Path, payload: dict[str, Any]) -> None:
    """An agent version: torch state dicts and plain data (loads with ``weights_only=True``)."""
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    atomic_write(path, buffer.getvalue())


def load_tensors(path: Path, what: str) -> Any:
    """A file of tensors and plain data, by ``torch.load(weights_only=True)``: a truncated,
    foreign or malicious file (one that would run code) is a RunDirectoryError, never run."""
    try:
        with warnings.catch_warnings():  # garbage read as a pickle of an unknown protocol
            warnings.simplefilter("ignore", UserWarning)
            return torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise RunDirectoryError(f"{path} is missing{_FIX}") from None
    except pickle.UnpicklingError as error:
        found = re.search(r"Unsupported global: GLOBAL (\S+)", str(error))
        if found:  # an object of some class: loading it could run that class's code
            raise RunDirectoryError(
                f"{path} holds an object ({found.group(1)}) beside tensors and plain data, and "
                "was refused unread: an ordinary load would have run its code. Delete the file, "
                "and do not load it with torch.load(weights_only=False)"
            ) from None
        reason = " ".join(str(error).split("Check the documentation")[0].split())[-120:]
        raise RunDirectoryError(
            f"{path} is not a readable {what} (garbage: {reason}){_FIX}"
        ) from None
    except Exception as error:  # a damaged file makes the unpickler fail in any way
        reason = " ".join(str(error).split())[:160]
        raise RunDirectoryError(
            f"{path} is not a readable {what} (truncated or garbage: {reason}){_FIX}"
        ) from None


def load_checkpoint(path: Path) -> dict[str, Any]:
    """An agent version's checkpoint, its keys checked."""
    checkpoint = load_tensors(path, "checkpoint")
    missing = [
        key for key in CHECKPOINT_KEYS if not isinstance(checkpoint, dict) or key not in checkpoint
    ]
    if missing:
        raise RunDirectoryError(
            f"{path} is not a ballooncomp checkpoint: it lacks {', '.join(missing)}{_FIX}"
        )
    if not isinstance(checkpoint["weights"], dict) or not all(
        isinstance(value, torch.Tensor) for value in checkpoint["weights"].values()
    ):
        raise RunDirectoryError(f"{path}: its weights are not a state dict of tensors{_FIX}")
    return checkpoint


# --------------------------------------------------------------------- resume state
def save_state(run: Path, plain: dict[str, Any], tensors: dict[str, Any]) -> None:
    """Save a resumable state: tensors in a new ``state-NNNNNN.pt``, then ``state.json`` naming
    it (the commit: a state is whole or not there), then the older tensor file goes."""
    previous = state_files(run)
    number = 1 + max((int(path.stem.split("-")[1]) for path in previous), default=0)
    name = f"state-{number:06d}.pt"
    buffer = io.BytesIO()
    torch.save(tensors, buffer)
    atomic_write(run / name, buffer.getvalue())
    write_json(run / STATE, {**plain, "tensors": name})
    for path in previous:
        path.unlink(missing_ok=True)


def state_files(run: Path) -> list[Path]:
    return sorted(path for path in run.glob("state-*.pt") if _TENSORS.fullmatch(path.name))


def load_state(run: Path) -> tuple[dict[str, Any], Any]:
    """The last saved state: state.json (the caller validates its fields) and its tensors."""
    plain = read_mapping(run / STATE)
    name = plain.get("tensors")
    if not isinstance(name, str) or not _TENSORS.fullmatch(name):
        raise RunDirectoryError(f"{run / STATE} names no tensor file of a state{_FIX}")
    return plain, load_tensors(run / name, "saved state")


def clear_state(run: Path) -> None:
    (run / STATE).unlink(missing_ok=True)
    for path in state_files(run):
        path.unlink(missing_ok=True)


# ------------------------------------------------------------------------- one writer
class RunLock:
    """One writer per run directory: ``.lock`` holds the writer's pid while it runs.

    A lock left by a process that is gone (killed) is taken over; one held by a live process is
    a RunDirectoryError naming it. Used as a context manager; released on exit, however it ends.
    """

    def __init__(self, run: Path) -> None:
        self.path = Path(run) / LOCK

    def __enter__(self) -> RunLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            try:
                handle = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                owner = self._owner()
                if owner is not None and _alive(owner):
                    raise RunDirectoryError(
                        f"{self.path.parent} is being written by process {owner}; wait for it to "
                        "end, or choose another --out"
                    ) from None
                # left by a process that is gone: take it over (one taker wins the rename)
                stale = self.path.with_name(f"{LOCK}.stale-{os.getpid()}")
                try:
                    os.replace(self.path, stale)
                    stale.unlink(missing_ok=True)
                except FileNotFoundError:
                    pass
                continue
            with os.fdopen(handle, "w") as stream:
                stream.write(str(os.getpid()))
            return self

    def _owner(self) -> int | None:
        try:
            text = self.path.read_text().strip()
        except OSError:
            return None
        return int(text) if text.isdigit() else None

    def __exit__(self, *exc: Any) -> None:
        if self._owner() == os.getpid():
            self.path.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs; a zombie (ended, not yet reaped, as killed workers are in a
    container without an init that reaps) counts as gone."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    try:  # Linux: the state letter follows the command name in parentheses
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return True
    return state not in ("Z", "X")
