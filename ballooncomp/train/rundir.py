"""Run directories: what a trial writes, read back validated, and never a file that runs code.

A run directory holds::

    config.yaml          the resolved training configuration (scenario included)
    run.json             what the folder is: {"format": "ballooncomp run", "version": 1}, with
                         a copy of that configuration and its digest (a resume refuses an
                         edited config.yaml); written after config.yaml, it is the commit of
                         the folder's creation: a folder without it holds no run yet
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

No file or folder of a run is a symbolic link (:func:`require_plain`): a shared run whose
``train.jsonl`` links to someone's file would otherwise have that file cut and appended to on
resume, and reads would leave the folder. A kill at any instant leaves a folder that resumes:
the instants are named by :func:`kill_point`, through which the tests kill a run at each.
"""

from __future__ import annotations

import errno
import hashlib
import io
import json
import multiprocessing
import os
import pickle
import re
import signal
import stat
import threading
import warnings
from pathlib import Path
from typing import Any

import torch
import yaml
from pydantic import Field, ValidationError

from ballooncomp.core.errors import ConfigError, UserError, format_path, problems
from ballooncomp.core.files import (
    atomic_write,
    read_config_file,
    read_json_lines,
    require_regular_file,
    writing,
)
from ballooncomp.core.schema import StrictModel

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


# ------------------------------------------------------------------ fault injection
#: names the instant at which the process kills itself (the tests' fault injection)
KILL_AT = "BALLOONCOMP_KILL_AT"
_passed: dict[str, int] = {}


def kill_point(instant: str) -> None:
    """Fault injection: with the environment variable ``BALLOONCOMP_KILL_AT=INSTANT`` (or
    ``INSTANT:N``, the N-th time this process passes it) the process kills itself here with
    SIGKILL, as ``kill -9`` or a power cut would, so that a test stops a run at an exact instant
    rather than by racing a timer. In a reproduction's pool worker it kills the reproduction
    (the worker's parent) and waits, so that the worker must end by itself, as it does when its
    reproduction dies. Unset (outside the tests), it does nothing.

    The instants, in the order a trial passes them: ``lock`` (the folder and its .lock made),
    ``config`` (config.yaml written), ``marker`` (run.json written: the run exists),
    ``started`` (its logs made); per unit of work ``unit`` (its logs and checkpoint written, the
    state not yet saved), ``tensors``, ``state`` and ``saved`` (see :func:`save_state`); at the
    end ``summary`` (summary.json written) and ``cleared`` (the state removed). A reproduction
    passes ``manifest`` (reproduction.json written) before its first trial.
    """
    wanted = os.environ.get(KILL_AT)
    if not wanted or wanted.partition(":")[0] != instant:
        return
    _passed[instant] = _passed.get(instant, 0) + 1
    if _passed[instant] != int(wanted.partition(":")[2] or 1):
        return
    parent = multiprocessing.parent_process()
    if parent is None:
        os.kill(os.getpid(), signal.SIGKILL)
    os.kill(parent.pid, signal.SIGKILL)
    threading.Event().wait()


# ------------------------------------------------------------------------- no links
def require_not_link(path: Path) -> Path:
    """``path`` unless it is a symbolic link, which a run directory never holds (a RunDirectoryError
    naming it): through one, a run would read or write outside its folder."""
    if Path(path).is_symlink():
        raise RunDirectoryError(
            f"{path} is a symbolic link; a run directory's files and folders are never links "
            "(through one, ballooncomp would read or write outside the run): replace it with "
            "the file itself, or use another folder"
        )
    return Path(path)


def require_plain(run: Path) -> Path:
    """``run`` if each of the run's own files in it is a regular file and ``checkpoints/`` a
    folder of regular files, none of them a link; else a RunDirectoryError naming the first
    that is not (a device or a pipe could be read without end, a link leads out of the run).
    Other files in the folder are not the run's, and are left alone."""
    run = Path(run)
    names = (MARKER, CONFIG, TRAIN, TEST, SUMMARY, STATE, LOCK, FLIGHT, CHECKPOINTS)
    paths = [run / name for name in names] + sorted(run.glob("state-*.pt"))
    if (run / CHECKPOINTS).is_dir() and not (run / CHECKPOINTS).is_symlink():
        paths += sorted((run / CHECKPOINTS).iterdir())
    for path in paths:
        try:
            mode = require_not_link(path).lstat().st_mode
        except FileNotFoundError:
            continue
        if path.name == CHECKPOINTS and path.parent == run:
            if not stat.S_ISDIR(mode):
                raise RunDirectoryError(f"{path} is not a folder{_FIX}")
        elif not stat.S_ISREG(mode):
            raise RunDirectoryError(
                f"{path} is not a regular file (a device, a pipe or a folder){_FIX}"
            )
    return run


def _open(path: Path, flags: int) -> int:
    """``os.open`` that never follows a link at ``path`` (a RunDirectoryError naming it) and
    never waits on a pipe; new files get an ordinary file's mode."""
    try:
        return os.open(path, flags | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC, 0o666)
    except OSError as error:
        if error.errno == errno.ELOOP:
            require_not_link(path)
        raise


# ----------------------------------------------------------------------- plain files
def write_json(path: Path, data: Any) -> None:
    atomic_write(path, (json.dumps(data, indent=2) + "\n").encode())


def write_yaml(path: Path, data: Any) -> None:
    atomic_write(path, yaml.safe_dump(data, sort_keys=False).encode())


def read_mapping(path: Path) -> dict[str, Any]:
    """A YAML or JSON file holding a mapping, read safely (never through a link); problems are a
    RunDirectoryError."""
    try:
        data = read_config_file(require_not_link(path), what="run file")
    except ConfigError as error:
        raise RunDirectoryError(f"{'; '.join(error.problems)}{_FIX}") from None
    if not isinstance(data, dict):
        raise RunDirectoryError(f"{path} holds {type(data).__name__}, not a mapping{_FIX}")
    return data


def read_jsonl(path: Path) -> list[dict[str, Any]]:
    """The rows of a JSON-lines log (none if it does not exist); a damaged line is named."""
    if not require_not_link(path).exists():
        return []
    try:
        return read_json_lines(path)
    except ConfigError as error:
        raise RunDirectoryError(f"{'; '.join(error.problems)}{_FIX}") from None


_FIX = " (the run directory is damaged or was not written by ballooncomp)"


# --------------------------------------------------------------------- the directory
def config_digest(config: dict[str, Any]) -> str:
    """The SHA-256 of a configuration as run, whatever the order of its keys."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def write_marker(run: Path, config: dict[str, Any] | None = None) -> None:
    """run.json, with a copy of the configuration as run and its digest when given."""
    recorded = {} if config is None else {"config_sha256": config_digest(config), "config": config}
    write_json(run / MARKER, {"format": FORMAT, "version": VERSION, **recorded})


def begin(run: Path, config: dict[str, Any]) -> None:
    """Make ``run`` a run directory of ``config``: config.yaml first, then run.json, which
    commits it; a folder killed between the two holds no run yet (:func:`unstarted`)."""
    write_yaml(run / CONFIG, config)
    kill_point("config")
    write_marker(run, config)
    kill_point("marker")


def unstarted(run: Path) -> bool:
    """Whether ``run`` is a folder a trial was killed in as it began: its .lock or config.yaml
    there, but no run.json and nothing trained. It holds no run yet, and is begun again from
    the start (with the same configuration)."""
    run = Path(run)
    if not run.is_dir() or os.path.lexists(run / MARKER):
        return False
    begun = any(os.path.lexists(run / name) for name in (LOCK, CONFIG))
    written = (TRAIN, TEST, SUMMARY, STATE, CHECKPOINTS)
    return (
        begun and not any(os.path.lexists(run / name) for name in written) and not state_files(run)
    )


def require_run(run: Path) -> Path:
    """``run`` if it is a readable run directory of this version, its files plain (no links:
    :func:`require_plain`), else a RunDirectoryError."""
    run = Path(run)
    if not run.is_dir():
        raise RunDirectoryError(
            f"{run} is not a directory; give a run directory made by `ballooncomp train`"
        )
    require_plain(run)
    if not (run / MARKER).exists():
        if unstarted(run):
            raise not_begun(run)
        if (run / CONFIG).exists():
            raise RunDirectoryError(
                f"{run} has no {MARKER}: it was made by a ballooncomp older than format "
                f"version {VERSION}, which this one cannot read; train it again"
            )
        raise RunDirectoryError(
            f"{run} is not a run directory (no {MARKER}); give one made by `ballooncomp train`"
        )
    marker = read_mapping(run / MARKER)
    version = marker.get("version")
    if marker.get("format") != FORMAT or type(version) is not int:  # True is no version
        raise RunDirectoryError(f"{run / MARKER} does not describe a ballooncomp run{_FIX}")
    if version != VERSION:
        raise RunDirectoryError(
            f"{run} is a run of format version {version}; this ballooncomp reads "
            f"version {VERSION}: use the ballooncomp that made it, or train it again"
        )
    if not (run / CONFIG).exists():
        raise RunDirectoryError(f"{run} has no {CONFIG}{_FIX}")
    return run


def resumable(run: Path, own_config: bool) -> bool:
    """Whether ``run`` holds a run to resume: True for a readable run of this version (else a
    RunDirectoryError), False for a folder a trial was killed in as it began, which is begun
    again from the start (with its own config.yaml, when ``own_config``, which it must hold)."""
    if not unstarted(run):
        require_run(run)
        return True
    if own_config and not (run / CONFIG).exists():
        raise not_begun(run)
    return False


def not_begun(run: Path) -> RunDirectoryError:
    return RunDirectoryError(
        f"{run} holds no run yet: a trial was stopped as it began (before its {MARKER}), and "
        f"nothing was trained; start it again with its configuration: "
        f"ballooncomp train CONFIG --out {run}"
    )


def read_run_config(run: Path) -> dict[str, Any]:
    """The config.yaml of a run :func:`require_run` checked, as data (the caller validates it
    as a training config)."""
    return read_mapping(run / CONFIG)


def recorded_config(run: Path) -> dict[str, Any] | None:
    """The configuration the run began with, as its run.json records it (the copy checked
    against its digest), or None for a run made before run.json recorded it; of a run
    :func:`require_run` checked."""
    marker = read_mapping(run / MARKER)
    if "config" not in marker and "config_sha256" not in marker:
        return None
    config, digest = marker.get("config"), marker.get("config_sha256")
    if not isinstance(config, dict) or digest != config_digest(config):
        raise RunDirectoryError(
            f"{run / MARKER}: its copy of the run's configuration does not match its digest{_FIX}"
        )
    return config


class JsonLines:
    """An append-only JSON-lines file whose length is recorded with each saved state, never
    opened through a link."""

    def __init__(self, path: Path) -> None:
        self.path = path
        os.close(_open(path, os.O_WRONLY | os.O_CREAT))

    def append(self, rows: list[dict]) -> None:
        if not rows:
            return
        with (
            writing(self.path),  # a full disk's error names the log
            os.fdopen(_open(self.path, os.O_WRONLY | os.O_APPEND), "ab") as stream,
        ):
            stream.write("".join(json.dumps(row) + "\n" for row in rows).encode())
            stream.flush()
            os.fsync(stream.fileno())

    def size(self) -> int:
        return self.path.lstat().st_size

    def check(self, size: int) -> None:
        """A RunDirectoryError if the file is shorter than ``size`` (what a state recorded)."""
        if self.size() < size:
            raise RunDirectoryError(
                f"{self.path} is {self.size()} bytes, shorter than the {size} its saved state "
                f"recorded: it was cut or replaced; the run cannot be resumed as it was"
            )

    def rows(self, size: int) -> int:
        """How many lines the first ``size`` bytes hold (read in parts: a log may be large);
        a RunDirectoryError unless they end where a line ends, as a saved state records them."""
        count, left, last = 0, size, b"\n"
        with os.fdopen(_open(self.path, os.O_RDONLY), "rb") as stream:
            while left > 0 and (chunk := stream.read(min(left, 1 << 20))):
                count, left, last = count + chunk.count(b"\n"), left - len(chunk), chunk[-1:]
        if left > 0 or last != b"\n":
            raise RunDirectoryError(
                f"{self.path}: the {size} bytes its saved state recorded do not end at a line's "
                "end; the run cannot be resumed as it was"
            )
        return count

    def truncate(self, size: int) -> None:
        """Cut the file back to ``size`` bytes: drop lines written after the last saved state."""
        handle = _open(self.path, os.O_WRONLY)
        try:
            os.ftruncate(handle, size)
        finally:
            os.close(handle)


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
    try:  # a regular file of bounded size: a pipe or a device would be read without end
        require_regular_file(require_not_link(path), what, MAX_TENSOR_BYTES)
    except ConfigError as error:
        raise RunDirectoryError(f"{error.problems[0]}{_FIX}") from None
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


#: the largest tensor file read (a checkpoint or a saved state): a network of the largest
#: size a training config allows is far smaller; a file beyond it is not one ballooncomp wrote
MAX_TENSOR_BYTES = 2_000_000_000


class CheckpointInfo(StrictModel):
    """What a checkpoint says of its agent version besides the network (which
    ``train.networks.checked_spec`` checks): the numbers reports and labels show."""

    task: int = Field(ge=1, le=1_000_000, description="the curriculum task it was trained on")
    iteration: int = Field(ge=0, le=10**12, description="its training iterations on that task")
    test_success: float = Field(ge=0.0, le=1.0, description="its success in the task's test")
    value: float | int | str | list | dict | None = Field(
        description="the task's curriculum value (plain data)"
    )
    others: int = Field(
        0, ge=0, le=100_000, description="the other balloons it observes (observe_others)"
    )


def load_checkpoint(path: Path) -> dict[str, Any]:
    """An agent version's checkpoint, its keys and the numbers it reports checked (its network
    is checked where it is built: ``train.networks.load_agent``)."""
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
    try:
        CheckpointInfo.model_validate(
            {key: checkpoint[key] for key in CheckpointInfo.model_fields if key in checkpoint}
        )
    except ValidationError as error:
        found = "; ".join(
            f"{format_path(where)}: {what}" for where, what in problems(error, CheckpointInfo)
        )
        raise RunDirectoryError(f"{path}: {found}{_FIX}") from None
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
    kill_point("tensors")
    write_json(run / STATE, {**plain, "tensors": name})
    kill_point("state")
    for path in previous:
        path.unlink(missing_ok=True)
    kill_point("saved")


def left_over(run: Path) -> bool:
    """Whether a run holds its saved state or its lock beside its summary: it was killed as it
    ended, and its resume only clears them."""
    return os.path.lexists(run / STATE) or os.path.lexists(run / LOCK) or bool(state_files(run))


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
            kill_point("lock")
            return self

    def _owner(self) -> int | None:
        """The pid in .lock, or None; read within a few bytes, never through a link (which
        could lead to /dev/zero) nor from anything but a regular file."""
        try:
            handle = _open(self.path, os.O_RDONLY)
        except OSError:  # gone, or unreadable: no owner to wait for
            return None
        try:
            if not stat.S_ISREG(os.fstat(handle).st_mode):
                raise RunDirectoryError(
                    f"{self.path} is not a regular file (a device, a pipe or a folder){_FIX}"
                )
            text = os.read(handle, 16).decode("ascii", "replace").strip()
        finally:
            os.close(handle)
        return int(text) if text.isdigit() and int(text) < 2**31 else None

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
