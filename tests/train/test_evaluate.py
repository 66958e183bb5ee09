"""The test protocol: episodes read in round-robin order, counted within the step budget."""

from __future__ import annotations

import numpy as np
import pytest

import ballooncomp
from ballooncomp.train import evaluate
from ballooncomp.train.evaluate import actor_of, run_test


class FixedLengthVector:
    """A stand-in vector env whose environment ``i`` always ends its episodes after ``lengths[i]``
    steps, with reward 1 for environments in ``winners``."""

    def __init__(self, lengths: list[int], winners: set[int]):
        self.lengths, self.winners = np.array(lengths), winners
        self.age = np.zeros(len(lengths), dtype=np.int64)

    def observation(self) -> dict:
        return {"age": self.age[:, None].astype(np.float32)}

    def reset(self, seed=None, options=None):
        mask = np.ones(len(self.age), bool) if options is None else options["reset_mask"]
        self.age[mask] = 0
        return self.observation(), {}

    def step(self, actions):
        self.age += 1
        ended = self.age >= self.lengths
        reward = np.where(ended & np.isin(np.arange(len(self.age)), list(self.winners)), 1.0, 0.0)
        return self.observation(), reward, ended, np.zeros_like(ended), {}


def fake_vector(monkeypatch, lengths: list[int], winners: set[int]) -> None:
    monkeypatch.setattr(
        evaluate,
        "BalloonVectorEnv",
        lambda envs, scenario, **_: FixedLengthVector(lengths, winners),
    )


def always_descend(flat, rng):
    return np.zeros(len(flat), dtype=np.int64)


def test_short_episodes_are_not_favoured(monkeypatch):
    # environment 0 wins in 2 steps, environment 1 loses in 10. One environment running the
    # round-robin sequence 2, 10, 2, 10, ... fits 8 of each (96 steps) and a ninth short one.
    fake_vector(monkeypatch, [2, 10], winners={0})
    result = run_test(always_descend, None, steps=100, envs=2)
    assert result.episodes == 17
    assert result.successes == 9
    assert result.reward == pytest.approx(9 / 17)
    # counting whatever ended in 50 steps per environment would give 25 wins in 30 episodes
    assert result.reward < 0.6


def test_no_counted_episode_ends_after_the_budget(monkeypatch):
    fake_vector(monkeypatch, [7, 3, 5], winners={1})
    result = run_test(always_descend, None, steps=40, envs=3)
    # round robin 7, 3, 5, 7, 3, 5, 7: 37 steps, the next (3) would end at 40, still within
    assert result.episodes == 8
    assert result.episodes * result.mean_length == 40
    assert result.min_length == 3 and result.max_length == 7


def test_episodes_mode_takes_the_first_episodes_in_order(monkeypatch):
    fake_vector(monkeypatch, [1, 50], winners={1})
    result = run_test(always_descend, None, episodes=4, envs=2)
    # order: 1, 50, 1, 50; one winner of length 50 per pair
    assert result.episodes == 4
    assert result.successes == 2
    assert result.mean_length == pytest.approx(25.5)


def test_an_episode_too_long_for_the_budget_gives_an_empty_result(monkeypatch):
    fake_vector(monkeypatch, [30], winners={0})
    result = run_test(always_descend, None, steps=20, envs=1)
    assert result.episodes == 0 and result.reward == 0.0


def test_real_run_uses_at_most_the_budget_and_is_reproducible():
    scenario = ballooncomp.load_scenario("paper", vertical_speed=0.25)
    actor = actor_of(None, greedy=False, num_actions=2)
    first = run_test(actor, scenario, steps=600, envs=5, seed=3)
    again = run_test(actor, scenario, steps=600, envs=5, seed=3)
    assert first == again
    assert 0 < first.episodes * first.mean_length <= 600
    assert first.min_length >= 1
