"""Curricula: the paper's schedules, and the adaptive curriculum's rules on a stub agent."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ballooncomp.train import curriculum as schedules
from ballooncomp.train import rundir
from ballooncomp.train.config import AdaptiveConfig, TrainConfig
from ballooncomp.train.evaluate import TestResult

# docs/paper.md §2, as printed (5 decimals).
PAPER = {
    "fast": [
        0.25000,
        0.12500,
        0.08333,
        0.06250,
        0.05000,
        0.04167,
        0.03571,
        0.03125,
        0.02778,
        0.02500,
    ],
    "slow": [
        0.25000,
        0.24722,
        0.24375,
        0.23929,
        0.23333,
        0.22500,
        0.21250,
        0.19167,
        0.15000,
        0.02500,
    ],
    "linear": [
        0.25000,
        0.22500,
        0.20000,
        0.17500,
        0.15000,
        0.12500,
        0.10000,
        0.07500,
        0.05000,
        0.02500,
    ],
    "two_steps": [0.25, 0.025],
    "from_scratch": [0.025],
}


@pytest.mark.parametrize("name", list(PAPER))
def test_fixed_curricula_equal_the_reference(name):
    assert schedules.fixed_schedule(name) == pytest.approx(PAPER[name], abs=5e-6)


def test_candidates_lie_between_goal_and_current_and_snap_to_the_goal():
    config = AdaptiveConfig(samples=2000)
    candidates = schedules.draw_candidates(config, 0.1, np.random.default_rng(0))
    assert all(0.025 <= c <= 0.1 for c in candidates)
    assert 0.025 in candidates  # samples within 1 % of the goal became the goal
    assert not any(0.025 < c <= 0.02525 for c in candidates)


def test_choice_is_the_lowest_in_the_band_else_the_best():
    config = AdaptiveConfig()
    candidates = [0.2, 0.05, 0.1, 0.03, 0.07]
    assert schedules.choose_candidate(candidates, [0.9, 0.3, 0.45, 0.1, 0.2], config) == 1  # 0.05
    assert (
        schedules.choose_candidate(candidates, [0.9, 0.6, 0.55, 0.1, 0.19], config) == 0
    )  # best R
    assert (
        schedules.choose_candidate(candidates, [0.5, 0.5, 0.2, 0.1, 0.19], config) == 2
    )  # R_max excluded


def test_interpolation_works_for_points_too():
    assert schedules.interpolate([0.5, 0.5, 0.0], [0.5, 0.1, 0.0], 0.5) == [0.5, 0.3, 0.0]
    assert schedules.near_goal([0.5, 0.5, 0.0], [0.5, 0.5, 0.0], 1.01)


class StubAgent:
    """A stand-in for training and testing: the test reward of a vertical speed is known.

    The agent solves speeds at or above its skill (R = 1), half-solves those a little below
    (R = 0.3), and fails the rest; training on a speed lowers its skill to 0.8 × that speed.
    """

    def __init__(self) -> None:
        self.skill = 0.25

    def reward(self, value: float) -> float:
        if value >= self.skill:
            return 1.0
        return 0.3 if value >= 0.6 * self.skill else 0.0


def test_adaptive_curriculum_follows_algorithm_3(tmp_path: Path, monkeypatch):
    from ballooncomp.train import runner

    stub = StubAgent()

    def fake_train(self) -> None:
        task = self.state.tasks[-1]
        stub.skill = min(stub.skill, 0.8 * task.value)
        task.iterations += 1
        task.mastered = True
        self.state.phase = "goal"

    def fake_test(self, value, kind, *keys, greedy=None, protocol=False):
        reward = stub.reward(value)
        task = self.state.tasks[-1]
        self.test_log.append(
            [
                {
                    "kind": kind,
                    "task": task.number,
                    "value": value,
                    "reward": reward,
                    "sampling_iteration": self.state.sampling_iteration,
                    "protocol": protocol,
                }
            ]
        )
        return TestResult(reward, reward, 10, int(reward * 10), 10.0, 1, 20)

    monkeypatch.setattr(runner.Trial, "_train", fake_train)
    monkeypatch.setattr(runner.Trial, "_test", fake_test)
    config = TrainConfig(curriculum={"schedule": "adaptive"}, seed=3)
    summary = runner.Trial(config, tmp_path / "run").run()
    tests = rundir.read_jsonl(tmp_path / "run" / rundir.TEST)
    tasks = summary.task_list
    assert tasks[0].value == 0.25
    # Each sampling round: 20 candidates in [goal, current]; the lowest with 0.2 ≤ R < 0.5 wins.
    for round_number in range(2, len(tasks) + 1):
        samples = [
            t for t in tests if t["kind"] == "sample" and t["sampling_iteration"] == round_number
        ]
        assert len(samples) == 20
        previous = tasks[round_number - 2].value
        assert all(0.025 <= s["value"] <= previous for s in samples)
        band = [s["value"] for s in samples if 0.2 <= s["reward"] < 0.5]
        expected = min(band) if band else max(samples, key=lambda s: s["reward"])["value"]
        assert tasks[round_number - 1].value == expected
    # It stops once the goal task is mastered or trained on, within 10 iterations.
    assert summary.tasks == len(tasks) <= 10
    last_goal_test = [t for t in tests if t["kind"] == "goal"][-1]
    assert last_goal_test["reward"] >= 0.75 or tasks[-1].value == 0.025
    final = [t for t in tests if t["kind"] == "final"]
    # As the paper reports it: the goal test after the last sampling iteration; the retest of
    # the agent after the last training is kept beside it
    assert summary.final_test_reward == summary.final_success == last_goal_test["reward"]
    assert summary.final_retest_reward == final[0]["reward"]
    # goal and candidate tests are always the paper's test, whatever the configured test is
    assert all(t["protocol"] for t in tests if t["kind"] in ("goal", "sample"))
