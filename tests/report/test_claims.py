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
        "from_scratch_explore": 180_000,  # ours, beyond the paper: not in its ranking (a bug)
    }
    first, second, third = claims.adaptive_claims(runs, steps)
    assert first.verdict == claims.PARTLY  # one of two trials below 0.1
    assert second.verdict == claims.REPRODUCED  # at most 5 tasks, mean 4.5
    assert third.verdict == claims.REPRODUCED and "adaptive is number 2" in third.evidence
    assert "from_scratch_explore" not in third.evidence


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


def two_task_run(before: float, after: float) -> FakeRun:
    episodes = [
        {"total_steps": s, "reward": before if s <= 1000 else after} for s in range(10, 2001, 10)
    ]
    return FakeRun(summary(task_list=task_list(0.25, 0.025), final_test_reward=0.0), episodes)


def test_a_run_that_never_learned_cannot_collapse():
    # The case found on main: 0.030 before, 0.000 after, once called "reproduced".
    claim = claims.collapse_claim("slow", [two_task_run(0.03, 0.0)])
    assert claim.verdict == claims.NOT and f"before at least {claims.LEARNED}" in claim.rule
    assert claims.collapse_claim("slow", [two_task_run(0.6, 0.5)]).verdict == claims.PARTLY
    assert claims.collapse_claim("slow", [two_task_run(0.6, 0.7)]).verdict == claims.NOT
    # the reproduction's own runs: 0.493 before, 0.067 after (fast preset, two steps)
    assert claims.collapse_claim("slow", [two_task_run(0.493, 0.067)]).verdict == claims.REPRODUCED


def scratch_run(reward: float, steps: int) -> FakeRun:
    episodes = [{"total_steps": s, "reward": reward} for s in range(10, 2001, 10)]
    return FakeRun(summary(final_test_reward=reward, training_steps=steps), episodes)


def test_from_scratch_silence_counts_only_after_real_training():
    long, short = scratch_run(0.0, 200_000), scratch_run(0.0, 5_000)
    assert claims.from_scratch_claim([long, long]).verdict == claims.REPRODUCED
    assert claims.from_scratch_claim([long, short]).verdict == claims.NOT  # stopped early
    assert claims.from_scratch_claim([scratch_run(0.5, 200_000)]).verdict == claims.NOT  # learned


def heatmap(row10: list[float]) -> dict:
    tasks = [1, 3, 6, 8, 10]
    rows = {v: [0.7] * 5 for v in (6, 8)}
    rows[10] = row10
    return {"fast": {"mean": [rows[v] for v in (6, 8, 10)], "tasks": tasks, "versions": [6, 8, 10]}}


def test_equally_good_means_good_everywhere():
    equal_and_good, equal_and_bad = heatmap([0.8] * 5), heatmap([0.0] * 5)
    assert claims.forgetting_claims(equal_and_good)[0].verdict == claims.REPRODUCED
    assert claims.forgetting_claims(equal_and_bad)[0].verdict == claims.NOT  # spread 0, but bad
    assert claims.forgetting_claims(heatmap([0.55, 0.8, 0.8, 0.8, 0.8]))[0].verdict == claims.PARTLY
    assert claims.forgetting_claims(equal_and_good)[1].verdict == claims.REPRODUCED  # 0.7 and 0.7


def table_row(steps: float, reward: float) -> SimpleNamespace:
    spread = lambda mean: SimpleNamespace(mean=mean)  # noqa: E731
    return SimpleNamespace(
        experiment="fast",
        trials=10,
        spreads={
            "training_steps": spread(steps),
            "final_test_reward": spread(reward),
            "tasks": spread(10),
        },
    )


def test_table_verdicts_need_a_test_reward_that_shows_learning():
    paper = {"fast": {"training_steps": 142_274.4, "tasks": 10.0, "final_test_reward": 0.84}}

    def verdict(steps, reward):
        return claims.table_claims([table_row(steps, reward)], paper)[0].verdict

    assert verdict(140_000, 0.80) == claims.REPRODUCED
    assert verdict(140_000, 0.50) == claims.PARTLY  # the steps, and half the reward at least
    assert verdict(140_000, 0.00) == claims.NOT  # the steps of a run that learned nothing
    assert verdict(400_000, 0.80) == claims.PARTLY
    assert verdict(400_000, 0.20) == claims.NOT


def test_adaptive_goal_speed_must_be_trained_and_rankings_need_a_field():
    reached = FakeRun(summary(task_list=task_list(0.25, 0.08, 0.025), tasks=4), [])
    stopped = FakeRun(summary(task_list=task_list(0.25, 0.08, 0.04), tasks=4), [])
    few = {"fast": 1.0, "adaptive": 2.0}
    _, goal, *rest = claims.adaptive_claims([reached, stopped], few)
    assert goal.verdict == claims.NOT and rest == []  # one trial never trained the goal speed
    _, goal, *_ = claims.adaptive_claims([reached, reached], few)
    assert goal.verdict == claims.REPRODUCED  # 4 tasks each, mean 4.0


def test_exploration_needs_no_curriculum_only_with_greedy_mastery_in_budget():
    def runs(*trials):
        return [FakeRun(summary(final_greedy_success=g, training_steps=s), []) for g, s in trials]

    good = runs((1.0, 80_000), (1.0, 150_000), (0.9, 290_000))
    claim = claims.explore_claim(good)
    assert claim.verdict == claims.REPRODUCED and "[1.0, 1.0, 0.9]" in claim.evidence
    # Landing only when sampling (greedy median 0.9), over budget, or too few trials: no.
    assert claims.explore_claim(runs((1.0, 1), (0.9, 1), (0.9, 1))).verdict == claims.NOT
    assert claims.explore_claim(runs((1.0, 1), (1.0, 310_000), (1.0, 400_000))).verdict == (
        claims.NOT
    )
    assert claims.explore_claim(good[:2]).verdict == claims.NOT
    assert claims.explore_claim([]) is None
