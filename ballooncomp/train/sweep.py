"""Many trials: the paper's experiments, in a local process pool or as Ray tasks.

A reproduction directory holds one run directory per trial::

    DIR/
      reproduction.json                 what was asked: presets, experiments, trials, seed
      <preset>/<experiment>/trial-NN/   a run directory (see ballooncomp.train.rundir)

Trial NN of every experiment uses seed ``seed + NN``. Each trial is resumable on its own, so an
interrupted reproduction resumes with ``resume=True``: finished trials are skipped, interrupted
ones continue from their last saved state, and none is lost.
"""

from __future__ import annotations

import contextlib
import copy
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import Field, ValidationError

from ballooncomp.core.errors import UserError, explain
from ballooncomp.core.files import writable_folder
from ballooncomp.core.parallel import as_finished, check_backend
from ballooncomp.core.schema import SEED_LIMIT, Seed, StrictModel
from ballooncomp.core.version import (
    COMMIT_PATTERN,
    UNKNOWN,
    VERSION_PATTERN,
    package_version,
    source_commit,
)
from ballooncomp.scenario.overrides import changed_fields
from ballooncomp.train import rundir
from ballooncomp.train.config import PRESETS, TrainConfig
from ballooncomp.train.schedules import CURRICULA
from ballooncomp.train.summary import RunSummary

#: each experiment's training fields: the paper's, one per curriculum (fast, slow, linear,
#: two_steps, from_scratch, adaptive), and ours beyond it
EXPERIMENTS: dict[str, dict[str, Any]] = {
    **{name: {"curriculum": {"schedule": name}} for name in CURRICULA},
    # The final task alone, with a count-based exploration bonus, for 300,000 steps at most.
    "from_scratch_explore": {
        "curriculum": {"schedule": "from_scratch", "max_iterations": 100_000, "max_steps": 300_000},
        "exploration": {"kind": "count"},
    },
}
MANIFEST = "reproduction.json"
# What a new reproduction runs where nothing else is asked (the manifest's fields).
DEFAULTS = {
    "presets": ["paper"],
    "experiments": list(EXPERIMENTS),
    "trials": 10,
    "seed": 0,
    "overrides": {},
}


class Manifest(StrictModel):
    """reproduction.json: what a reproduction was asked to run."""

    presets: list[str] = Field(min_length=1)
    experiments: list[str]
    trials: int = Field(ge=1)
    seed: Seed
    overrides: dict[str, Any]
    # The code the reproduction began with (each trial's summary records its own).
    version: str = Field(UNKNOWN, pattern=VERSION_PATTERN)
    commit: str = Field(UNKNOWN, pattern=COMMIT_PATTERN)


def read_manifest(root: Path) -> dict[str, Any]:
    """The reproduction's manifest, validated; a damaged one is one UserError naming it."""
    path = Path(root) / MANIFEST
    data = rundir.read_mapping(path)
    try:
        return Manifest.model_validate(data).model_dump()
    except ValidationError as error:
        raise UserError(
            f"{path} is not a reproduction manifest: {'; '.join(explain(error, Manifest))}"
        ) from None


@dataclass(frozen=True)
class TrialJob:
    """One trial of a reproduction: what to train and where."""

    preset: str
    experiment: str
    trial: int
    seed: int
    out: str
    overrides: tuple[tuple[str, Any], ...] = ()

    def config(self) -> TrainConfig:
        from ballooncomp.train.config import load_train_config

        data = {
            "preset": self.preset,
            **copy.deepcopy(EXPERIMENTS[self.experiment]),
            "seed": self.seed,
            "trial": self.trial,
        }
        return load_train_config(data, **dict(self.overrides))


def run_trial(job: TrialJob) -> dict[str, Any]:
    """Train (or finish) one trial; its summary. Runs in a worker process or a Ray task."""
    from ballooncomp.train.runner import Trial

    out = Path(job.out)
    resume = (out / rundir.MARKER).exists()
    return Trial(job.config(), out).run(resume=resume)


def trial_dir(root: Path, preset: str, experiment: str, trial: int) -> Path:
    return root / preset / experiment / f"trial-{trial:02d}"


def plan(
    root: Path,
    presets: Sequence[str],
    experiments: Sequence[str],
    trials: int,
    seed: int,
    overrides: dict[str, Any] | None = None,
) -> list[TrialJob]:
    """Every trial of the reproduction, in a fixed order."""
    for preset in presets:
        if preset not in PRESETS:
            raise UserError(f"unknown preset {preset!r}; use {', '.join(PRESETS)}")
    if not experiments:
        raise UserError(f"no experiment given; give one or more of {', '.join(EXPERIMENTS)}")
    for experiment in experiments:
        if experiment not in EXPERIMENTS:
            raise UserError(f"unknown experiment {experiment!r}; use {', '.join(EXPERIMENTS)}")
    if seed + trials > SEED_LIMIT:  # trial NN's seed is seed + NN
        raise UserError(
            f"seed {seed} with {trials} trials gives trial seeds up to {seed + trials - 1}; "
            f"seeds are below 2³² ({SEED_LIMIT:,}): give a seed of at most {SEED_LIMIT - trials}"
        )
    frozen = tuple(sorted((overrides or {}).items()))
    return [
        TrialJob(
            preset,
            experiment,
            number,
            seed + number,
            str(trial_dir(root, preset, experiment, number)),
            frozen,
        )
        for preset in presets
        for experiment in experiments
        for number in range(trials)
    ]


Progress = Callable[[dict[str, int]], None]


def reproduce(
    root: Path,
    *,
    presets: Sequence[str] | None = None,
    experiments: Sequence[str] | None = None,
    trials: int | None = None,
    seed: int | None = None,
    jobs: int | None = None,
    backend: str = "local",
    address: str | None = None,
    resume: bool = False,
    overrides: dict[str, Any] | None = None,
    progress: Progress | None = None,
) -> list[dict[str, Any]]:
    """Run every trial of the reproduction; the summaries, in plan order.

    ``presets``, ``experiments``, ``trials``, ``seed`` and ``overrides`` left as None take the
    reproduction's own values when resuming, else the defaults (paper preset, every experiment,
    10 trials, seed 0, no overrides); given ones must match a resumed reproduction's.
    ``jobs``: trials side by side (default: the number of cores), each on one core.
    ``backend``: ``local`` (a process pool) or ``ray`` (Ray tasks; ``address`` of a cluster, or a
    local Ray instance when None). Both give identical summaries for the same seeds.
    """
    root = Path(root)
    asked = {
        "presets": None if presets is None else list(presets),
        "experiments": None if experiments is None else list(experiments),
        "trials": trials,
        "seed": seed,
        "overrides": overrides,
    }
    check_backend(backend)
    if root.exists() and not root.is_dir():
        raise UserError(f"--out {root} is a file; give a folder for the reproduction")
    if (root / MANIFEST).exists() and not resume:
        raise UserError(
            f"{root} already holds a reproduction; pass --resume to continue it or choose another --out"
        )
    if resume and not (root / MANIFEST).exists():
        raise UserError(
            f"{root} holds no reproduction to resume (no {MANIFEST}); drop --resume to start one"
        )
    stored = read_manifest(root) if resume else None
    manifest = _manifest(asked, stored, root)
    # Plan (and so validate) before writing anything: a typo must leave no manifest behind.
    jobs_list = plan(
        root,
        manifest["presets"],
        manifest["experiments"],
        manifest["trials"],
        manifest["seed"],
        manifest["overrides"],
    )
    if jobs_list:
        jobs_list[0].config()  # the overrides too
    _require_plain_trials(jobs_list)
    writable_folder(root, "--out")
    root.mkdir(parents=True, exist_ok=True)
    rundir.write_json(root / MANIFEST, manifest)
    rundir.kill_point("manifest")
    results: dict[int, dict[str, Any]] = {}
    pending = []
    for index, job in enumerate(jobs_list):
        summary = Path(job.out) / rundir.SUMMARY
        if summary.exists() and not rundir.left_over(Path(job.out)):
            results[index] = RunSummary.read(summary)
        else:
            pending.append(index)
    report = progress or (lambda _: None)
    counts = {"done": len(results), "running": 0, "left": len(pending), "total": len(jobs_list)}
    report(dict(counts))
    workers = jobs or os.cpu_count() or 1

    def running(now: int, left: int) -> None:
        counts.update(running=now, left=left)
        report(dict(counts))

    trials = [jobs_list[index] for index in pending]
    finished = as_finished(run_trial, trials, workers, backend, address, running)
    with contextlib.closing(finished):
        for position, summary in finished:
            results[pending[position]] = summary
            counts["done"] += 1
    counts.update(running=0, left=0)
    report(dict(counts))
    return [results[index] for index in range(len(jobs_list))]


def _require_plain_trials(jobs: list[TrialJob]) -> None:
    """No folder of the reproduction (a preset's, an experiment's, a trial's) is a link, nor
    any trial's file: through one, a shared reproduction would be resumed into other folders."""
    for job in jobs:
        out = Path(job.out)
        for folder in (out.parent.parent, out.parent, out):
            rundir.require_not_link(folder)
        if out.is_dir():
            rundir.require_plain(out)


def _manifest(asked: dict[str, Any], stored: dict[str, Any] | None, root: Path) -> dict[str, Any]:
    """What the reproduction runs: the stored manifest when resuming (it must not change: each
    trial resumes as it was planned), else what was asked, with the defaults for the rest."""
    if stored is None:
        made = {
            key: copy.deepcopy(DEFAULTS[key]) if value is None else value
            for key, value in asked.items()
        }
        return {**made, "version": package_version(), "commit": source_commit()}
    given = {key: value for key, value in asked.items() if value is not None}
    changed = [
        f"{key}: it has {old!r}, this asks for {new!r}"
        for key, old, new in changed_fields({key: stored.get(key) for key in given}, given)
    ]
    if changed:
        raise UserError(
            f"{root} holds a reproduction made with other settings ({'; '.join(changed)}); "
            "--resume continues it as it was made: drop what differs or choose another --out"
        )
    return stored
