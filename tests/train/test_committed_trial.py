"""The committed reproduction is current: one of its trials, rerun with today's code, gives the
committed numbers step for step.

The trial: the fast preset's fast curriculum, trial 0 (seed 0), as ``ballooncomp reproduce``
trains it (about a minute), kept in ``docs/reproduction/fast/fast/trial-00`` with its logs and
the processor it ran on. A change to the trainer, the environments, the tasks or the presets
that changes a training number fails here: rerun the reproduction and its report
(docs/reproduction.md) and commit them with the change.

Exact on the processor the trial ran on (torch's CPU kernels round by instruction set and
vendor, and one rounding apart the flights part); elsewhere within the tolerance below.
"""

from __future__ import annotations

import json
import platform
from pathlib import Path

import pytest
import torch
import yaml
from pydantic import BaseModel

from ballooncomp.scenario import Scenario
from ballooncomp.train.config import TrainConfig
from ballooncomp.train.runner import Trial
from ballooncomp.train.summary import RunSummary
from ballooncomp.train.sweep import TrialJob

COMMITTED = Path(__file__).parents[2] / "docs" / "reproduction" / "fast" / "fast" / "trial-00"
#: when the trial ended, how long it took and which code made it: not training numbers
NOT_COMPARED = {"wall_seconds", "finished_at", "version", "commit"}
#: a test's median result is no training number either (no table or figure reads it, and a
#: task's result rule may change without changing any reward)
NOT_COMPARED_IN_TESTS = {"median_result"}
#: elsewhere: the same tasks trained, the training steps within this factor of the committed
TOLERANCE = 1.5


def this_machine() -> dict[str, str]:
    cpuinfo = Path("/proc/cpuinfo")
    lines = cpuinfo.read_text().splitlines() if cpuinfo.exists() else []
    vendor = next((line.split(":", 1)[1].strip() for line in lines if "vendor_id" in line), "")
    return {
        "machine": platform.machine(),
        "vendor": vendor or "unknown",
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "torch": torch.__version__,
    }


def lines(path: Path, dropped: set[str] = frozenset()) -> list[dict]:
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    return [{k: v for k, v in row.items() if k not in dropped} for row in rows]


@pytest.fixture(scope="module")
def rerun(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("reproduction") / "trial-00"
    job = TrialJob("fast", "fast", 0, 0, str(out))
    Trial(job.config(), out).run()
    return out


def is_off(key: str, value: object, model: type[BaseModel] | None) -> bool:
    """Whether a configuration value is an option left off: None, or a field of the trial's
    configuration or of its scenario (or of their parts) at its default (``observe_others:
    false``, ``wind_observation: truth``, ``balloon.kind: kinematic``)."""
    field = None if model is None else model.model_fields.get(key)
    return value is None or (field is not None and value == field.default)


def part(model: type[BaseModel] | None, key: str) -> type[BaseModel] | None:
    """The model of ``model``'s field ``key`` where it is one (the scenario's ``balloon``)."""
    field = None if model is None else model.model_fields.get(key)
    kind = None if field is None else field.annotation
    return kind if isinstance(kind, type) and issubclass(kind, BaseModel) else None


def without_new_options(
    config: dict, committed: dict, model: type[BaseModel] | None = None
) -> dict:
    """``config`` less the options added since ``committed`` was made that are off (None, or
    a scenario field's default): a new option's default changes no number."""
    kept = {}
    for key, value in config.items():
        if key not in committed and is_off(key, value, model):
            continue
        if isinstance(value, dict) and isinstance(committed.get(key), dict):
            inner = Scenario if key == "scenario" and model is TrainConfig else part(model, key)
            value = without_new_options(value, committed[key], inner)
        kept[key] = value
    return kept


def test_the_committed_trial_is_todays_configuration(rerun):
    committed = yaml.safe_load((COMMITTED / "config.yaml").read_text())
    config = yaml.safe_load((rerun / "config.yaml").read_text())
    assert without_new_options(config, committed, TrainConfig) == committed, (
        "the fast preset's trial configuration changed since the committed reproduction: "
        "rerun it (docs/reproduction.md) and commit its report"
    )


def test_the_committed_trial_reruns_step_for_step(rerun):
    committed = RunSummary.read(COMMITTED / "summary.json").model_dump(exclude=NOT_COMPARED)
    summary = RunSummary.read(rerun / "summary.json").model_dump(exclude=NOT_COMPARED)
    made_on = json.loads((COMMITTED / "machine.json").read_text())
    if this_machine() == made_on:
        assert lines(rerun / "train.jsonl") == lines(COMMITTED / "train.jsonl")
        dropped = NOT_COMPARED_IN_TESTS
        assert lines(rerun / "test.jsonl", dropped) == lines(COMMITTED / "test.jsonl", dropped)
        assert summary == committed, (
            "today's code trains the committed trial differently: rerun the reproduction "
            "(docs/reproduction.md) and commit its report with the change"
        )
    else:  # another processor: the numbers may part after a rounding; the protocol may not
        assert summary["tasks"] == committed["tasks"]
        ratio = summary["training_steps"] / committed["training_steps"]
        assert 1 / TOLERANCE <= ratio <= TOLERANCE, (made_on, this_machine())
