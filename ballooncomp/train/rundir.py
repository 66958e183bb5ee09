"""Run directories: atomic files, JSON-lines metrics, agent checkpoints.

A run directory holds::

    config.yaml           the resolved training configuration (scenario included)
    train.jsonl           one line per training episode
    test.jsonl            one line per test
    checkpoints/          version-KK.pt: the best agent of task KK (torch state dicts + spec)
    summary.json          the trial's result, written when it ends
    state.pkl             everything needed to resume (removed once the trial ends)

Every file is replaced atomically (written beside, then renamed), so an interrupted run never
leaves a half-written file; JSON lines are appended and flushed, and on resume each file is cut
back to the length recorded with the last saved state.
"""

from __future__ import annotations

import io
import json
import os
import pickle
import tempfile
from pathlib import Path
from typing import Any

import torch
import yaml

from ballooncomp.core.errors import UserError

CONFIG, TRAIN, TEST, SUMMARY, STATE = (
    "config.yaml",
    "train.jsonl",
    "test.jsonl",
    "summary.json",
    "state.pkl",
)
CHECKPOINTS = "checkpoints"


class RunDirectoryError(UserError):
    """A path that is not (or not yet) a run directory."""


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the new one, never a part."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_json(path: Path, data: Any) -> None:
    atomic_write(path, (json.dumps(data, indent=2) + "\n").encode())


def write_yaml(path: Path, data: Any) -> None:
    atomic_write(path, yaml.safe_dump(data, sort_keys=False).encode())


def read_json(path: Path) -> Any:
    return json.loads(path.read_text())


def read_yaml(path: Path) -> Any:
    return yaml.safe_load(path.read_text())


def read_jsonl(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


class JsonLines:
    """An append-only JSON-lines file whose length can be recorded and restored."""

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

    def truncate(self, size: int) -> None:
        """Cut the file back to ``size`` bytes: drop lines written after the last saved state."""
        with self.path.open("r+b") as stream:
            stream.truncate(size)


def save_checkpoint(path: Path, payload: dict[str, Any]) -> None:
    """An agent version: torch state dicts and plain data (loads with ``weights_only=True``)."""
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    atomic_write(path, buffer.getvalue())


def load_checkpoint(path: Path) -> dict[str, Any]:
    return torch.load(path, map_location="cpu", weights_only=True)


def save_state(path: Path, state: Any) -> None:
    atomic_write(path, pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL))


def load_state(path: Path) -> Any:
    with path.open("rb") as stream:
        return pickle.load(stream)  # our own file, written by save_state


def checkpoint_path(run: Path, version: int) -> Path:
    return run / CHECKPOINTS / f"version-{version:02d}.pt"


def versions(run: Path) -> list[int]:
    """The agent versions saved in a run directory, sorted."""
    return sorted(int(p.stem.split("-")[1]) for p in (run / CHECKPOINTS).glob("version-*.pt"))


def require_run(run: Path) -> Path:
    """``run`` if it is a run directory, else a RunDirectoryError saying what is missing."""
    run = Path(run)
    if not run.is_dir():
        raise RunDirectoryError(
            f"{run} is not a directory; give a run directory made by `ballooncomp train`"
        )
    if not (run / CONFIG).exists():
        raise RunDirectoryError(
            f"{run} is not a run directory (no {CONFIG}); give one made by `ballooncomp train`"
        )
    return run
