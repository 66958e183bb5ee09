"""The paper's claims (docs/paper.md §3), checked against a reproduction's run directories.

Each claim gets the numbers that bear on it and a verdict — reproduced, partly, or not — by the
stated rule, so that docs/reproduction.md can quote them. The rules are deliberately simple and
written next to each verdict; the numbers are what matters.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ballooncomp.report.figures import moving_average, task_switches

REPRODUCED, PARTLY, NOT = "reproduced", "partly", "not reproduced"
#: a task counts as learned when its training reward (a moving mean over episodes, exploration
#: included, so below the test's) reaches this: a reward cannot collapse without it. The runs of
#: docs/reproduction.md stood at 0.49–0.74 before their collapse; the run that never learned at
#: 0.03.
LEARNED = 0.3
#: an agent is "about equally good" on its tasks only with test rewards of at least this mean
GOOD = 0.5
#: a from-scratch trial must have trained this long before its silence counts
FROM_SCRATCH_STEPS = 100_000


@dataclass(frozen=True)
class Claim:
    claim: str
    evidence: str
    verdict: str
    rule: str


def _mean(values: Sequence[float]) -> float:
    return float(statistics.fmean(values)) if values else float("nan")


def table_claims(rows: Sequence[Any], paper: dict[str, dict[str, float]]) -> list[Claim]:
    """Table 1, per experiment: our means against the paper's."""
    claims = []
    for row in rows:
        reference = paper.get(row.experiment)
        if reference is None:
            continue
        steps, reward = row.spreads["training_steps"].mean, row.spreads["final_test_reward"].mean
        tasks = row.spreads["tasks"].mean
        close_steps = abs(steps - reference["training_steps"]) <= 0.25 * reference["training_steps"]
        close_reward = abs(reward - reference["final_test_reward"]) <= 0.15
        learned = reward >= 0.5 * reference["final_test_reward"]  # the floor of "partly"
        verdict = (
            REPRODUCED
            if close_steps and close_reward
            else PARTLY
            if (close_steps or close_reward) and learned
            else NOT
        )
        claims.append(
            Claim(
                f"Table 1, {row.experiment}: {reference['training_steps']:,.1f} training steps, "
                f"{reference['tasks']:.1f} tasks, test reward {reference['final_test_reward']:.2f}",
                f"ours over {row.trials} trials: {steps:,.1f} steps, {tasks:.1f} tasks, test reward {reward:.3f}",
                verdict,
                "steps within ±25 % and test reward within ±0.15 of the paper's: reproduced; one of "
                "the two, with a test reward at least half the paper's: partly",
            )
        )
    return claims


def from_scratch_claim(runs: Sequence[Any]) -> Claim | None:
    if not runs:
        return None
    peaks = [
        float(moving_average([e["reward"] for e in run.episodes()]).max(initial=0.0))
        for run in runs
    ]
    successes = [sum(e["reward"] > 0 for e in run.episodes()) for run in runs]
    finals = [run.summary.final_test_reward for run in runs]
    trained = [run.summary.training_steps for run in runs]
    long_enough = min(trained) >= FROM_SCRATCH_STEPS
    verdict = REPRODUCED if max(peaks) < 0.05 and _mean(finals) < 0.05 and long_enough else NOT
    return Claim(
        "From scratch (vertical speed 0.025 only) shows no signs of life within the iteration limit",
        f"{len(runs)} trials: the best 100-episode moving average of training reward {max(peaks):.3f}; "
        f"successful training episodes per trial {successes}; final test reward mean {_mean(finals):.3f}; "
        f"training steps per trial {min(trained):,}–{max(trained):,}",
        verdict,
        f"best moving average and mean final test reward both below 0.05, every trial having "
        f"trained at least {FROM_SCRATCH_STEPS:,} steps: reproduced",
    )


#: "no curriculum is needed" with exploration: the final task mastered greedily within this
EXPLORE_STEPS = 300_000
#: ... with at least this greedy success, median over the trials
EXPLORE_GREEDY = 0.95


def explore_claim(runs: Sequence[Any]) -> Claim | None:
    """Ours, not the paper's: with an exploration bonus the final task needs no curriculum."""
    if not runs:
        return None
    greedy = [run.summary.final_greedy_success for run in runs]
    steps = [run.summary.training_steps for run in runs]
    met = (
        statistics.median(greedy) >= EXPLORE_GREEDY
        and statistics.median(steps) <= EXPLORE_STEPS
        and len(runs) >= 3
    )
    return Claim(
        "With exploration (a count bonus), no curriculum is needed: the final task alone is "
        "mastered (ours, beyond the paper)",
        f"{len(runs)} trials: greedy success per trial {[round(g, 3) for g in greedy]}; "
        f"training steps per trial {steps}",
        REPRODUCED if met else NOT,
        f"median greedy success ≥ {EXPLORE_GREEDY} and median training steps ≤ "
        f"{EXPLORE_STEPS:,}, over at least 3 trials: reproduced",
    )


def _matrix(
    heatmaps: dict[str, Any], experiment: str
) -> tuple[np.ndarray, list[int], list[int]] | None:
    entry = heatmaps.get(experiment)
    if entry is None:
        return None
    return np.array(entry["mean"]), list(entry["tasks"]), list(entry["versions"])


def forgetting_claims(heatmaps: dict[str, Any]) -> list[Claim]:
    found = _matrix(heatmaps, "fast")
    if found is None:
        return []
    matrix, tasks, versions = found
    claims = []
    if 10 in versions:
        row = matrix[versions.index(10)]
        values = ", ".join(f"task {t}: {v:.2f}" for t, v in zip(tasks, row, strict=True))
        spread, level = float(row.max() - row.min()), float(row.mean())
        good = level >= GOOD  # an agent bad everywhere is "equal" everywhere too
        claims.append(
            Claim(
                "Fast curriculum: no catastrophic forgetting — agent version 10 does about equally well on tasks 1, 3, 6, 8 and 10",
                f"version 10 (mean over trials): {values}; spread {spread:.2f}, mean {level:.2f}",
                NOT
                if not good
                else REPRODUCED
                if spread <= 0.15
                else PARTLY
                if spread <= 0.3
                else NOT,
                f"mean of version 10's rewards at least {GOOD} and their spread at most 0.15: "
                "reproduced; spread at most 0.3: partly",
            )
        )
    if 10 in tasks and {6, 8} <= set(versions):
        column = tasks.index(10)
        six, eight = (float(matrix[versions.index(v), column]) for v in (6, 8))
        near = [abs(value - 0.7) <= 0.15 for value in (six, eight)]
        claims.append(
            Claim(
                "Fast curriculum: agent versions 6 and 8 already reach about 0.7 on task 10",
                f"on task 10: version 6 {six:.2f}, version 8 {eight:.2f}",
                REPRODUCED if all(near) else PARTLY if any(near) else NOT,
                "each within 0.7 ± 0.15: reproduced; one of them: partly",
            )
        )
    return claims


def collapse_claim(experiment: str, runs: Sequence[Any]) -> Claim | None:
    """The average reward collapses when the last task starts (slow and two steps)."""
    befores, afters = [], []
    for run in runs:
        switches = task_switches(run.summary)
        if not switches:
            continue
        last_start = switches[-1]
        rewards = [(e["total_steps"], e["reward"]) for e in run.episodes()]
        before = [r for step, r in rewards if step <= last_start][-100:]
        after = [r for step, r in rewards if step > last_start][:100]
        if before and after:
            befores.append(_mean(before))
            afters.append(_mean(after))
    if not befores:
        return None
    before, after = _mean(befores), _mean(afters)
    learned = before >= LEARNED  # a run that never learned cannot collapse
    verdict = (
        NOT
        if not learned
        else REPRODUCED
        if after < 0.5 * before
        else PARTLY
        if after < before
        else NOT
    )
    return Claim(
        f"{experiment.replace('_', ' ').capitalize()}: the average reward collapses when the last task starts",
        f"{len(befores)} trials: mean training reward over the last 100 episodes before the last task "
        f"{before:.3f}, over its first 100 episodes {after:.3f}",
        verdict,
        f"before at least {LEARNED} and after below half of it: reproduced; after below before "
        "(same floor): partly",
    )


#: the curricula whose training steps the paper ranks (its Table 1's rows)
RANKED = ("fast", "slow", "linear", "two_steps", "adaptive")


def adaptive_claims(runs: Sequence[Any], steps_by_experiment: dict[str, float]) -> list[Claim]:
    if not runs:
        return []
    second = [run.summary.task_list[1].value for run in runs if len(run.summary.task_list) > 1]
    below = sum(value < 0.1 for value in second)
    tasks = [run.summary.tasks for run in runs]
    reached = [run for run in runs if abs(run.summary.task_list[-1].value - 0.025) < 1e-12]
    # the paper ranks its five curricula: not from scratch, nor experiments of ours beyond it
    ranking = sorted(
        (name for name in steps_by_experiment if name in RANKED),
        key=lambda name: -steps_by_experiment[name],
    )
    place = ranking.index("adaptive") + 1 if "adaptive" in ranking else None
    claims = [
        Claim(
            "Adaptive: in the second iteration the vertical speed falls from 0.25 to below 0.1",
            f"second task's speed below 0.1 in {below} of {len(second)} trials (speeds {', '.join(f'{v:.3f}' for v in second)})",
            REPRODUCED if second and below == len(second) else PARTLY if below else NOT,
            "all trials: reproduced; some: partly",
        ),
        Claim(
            "Adaptive: the goal speed is reached within at most 5 tasks, 4.4 on average",
            f"tasks per trial {tasks} (mean {_mean(tasks):.1f}); the goal speed trained in {len(reached)} of {len(runs)} trials",
            NOT
            if len(reached) < len(runs)
            else REPRODUCED
            if max(tasks) <= 5 and abs(_mean(tasks) - 4.4) <= 1.0
            else PARTLY
            if max(tasks) <= 5
            else NOT,
            "the goal speed trained in every trial, with at most 5 tasks and a mean within "
            "4.4 ± 1: reproduced; at most 5 tasks: partly",
        ),
    ]
    if place is not None and len(ranking) >= 3:  # a place among fewer says nothing
        order = ", ".join(f"{name} {steps_by_experiment[name]:,.0f}" for name in ranking)
        claims.append(
            Claim(
                "Adaptive: the second-highest number of training steps (of the five curricula of Table 1)",
                f"mean training steps, highest first: {order}; adaptive is number {place}",
                REPRODUCED if place == 2 else NOT,
                "second: reproduced",
            )
        )
    return claims


def claims_markdown(claims: Sequence[Claim], preset: str) -> str:
    lines = [
        f"# The paper's claims, {preset} preset",
        "",
        "Computed by `ballooncomp report` from the run directories.",
        "",
    ]
    lines += ["| claim | our numbers | verdict | rule |", "| --- | --- | --- | --- |"]
    lines += [f"| {c.claim} | {c.evidence} | **{c.verdict}** | {c.rule} |" for c in claims]
    return "\n".join(lines) + "\n"
