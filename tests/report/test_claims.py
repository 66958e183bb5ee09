"""The claims check: verdicts from known numbers."""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

from ballooncomp.report import claims


@dataclass
class FakeRun:
    summary: SimpleNamespace
    episode_rows: list

    def episodes(self):
        return self.episode_rows


def summary(**fields) -> SimpleNamespace:
    """The fields of a run summary the claims read."""
    return SimpleNamespace(**fields)


def task_list(*values, steps=1000):
    return [SimpleNamespace(value=v, steps=steps, iterations=1) for v in values]


def test_a_collapse_at_the_last_task_is_reproduced():
    # Two tasks of 1000 steps; good rewards before the switch, none after.
    episodes = [
        {"total_steps": s, "reward": 1.0 if s <= 1000 else 0.0} for s in range(10, 2001, 10)
    ]
    run = FakeRun(summary(task_list=task_list(0.25, 0.025), final_test_reward=0.0), episodes)
    claim = claims.collapse_claim("two_steps", [run])
    assert (
        claim.verdict == claims.REPRODUCED
        and "1.000" in claim.evidence
        and "0.000" in claim.evidence
    )


def test_adaptive_claims_count_speeds_tasks_and_the_step_ranking():
    runs = [
        FakeRun(summary(task_list=task_list(0.25, 0.08, 0.04, 0.025), tasks=4), []),
        FakeRun(summary(task_list=task_list(0.25, 0.12, 0.05, 0.03, 0.025), tasks=5), []),
    ]
    steps = {
        "fast": 140_000,
        "linear": 200_000,
        "adaptive": 170_000,
        "slow": 120_000,
        "from_scratch": 999_999,
    }
    first, second, third = claims.adaptive_claims(runs, steps)
    assert first.verdict == claims.PARTLY  # one of two trials below 0.1
    assert second.verdict == claims.REPRODUCED  # at most 5 tasks, mean 4.5
    assert third.verdict == claims.REPRODUCED and "adaptive is number 2" in third.evidence


def test_forgetting_claims_read_the_heat_map():
    heatmaps = {
        "fast": {
            "tasks": [1, 3, 6, 8, 10],
            "versions": [0, 1, 3, 6, 8, 10],
            "mean": [
                [0] * 5,
                [0.9, 0, 0, 0, 0],
                [0.8, 0.8, 0, 0, 0],
                [0.8, 0.8, 0.8, 0.6, 0.65],
                [0.8, 0.8, 0.8, 0.8, 0.75],
                [0.8, 0.78, 0.8, 0.79, 0.8],
            ],
        }
    }
    no_forgetting, early_versions = claims.forgetting_claims(heatmaps)
    assert no_forgetting.verdict == claims.REPRODUCED
    assert (
        early_versions.verdict == claims.REPRODUCED and "version 6 0.65" in early_versions.evidence
    )
