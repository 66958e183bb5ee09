"""The test protocol: episodes read in round-robin order, counted within the step budget."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import ballooncomp
from ballooncomp.envs.rollout import Flight
from ballooncomp.pilots.scripted import RandomPilot
from ballooncomp.train import evaluate
from ballooncomp.train.evaluate import run_test


class FixedLengthRollout:
    """A stand-in rollout whose environment ``i`` always ends its episodes after ``lengths[i]``
    steps, successful for environments in ``winners``."""

    def __init__(self, lengths: list[int], winners: set[int]):
        self.lengths, self.winners = np.array(lengths), winners
        self.length = np.zeros((len(lengths), 1), dtype=np.int64)
        self.flying = np.ones_like(self.length, dtype=bool)

    def step(self) -> SimpleNamespace:
        self.length += 1
        ended = np.flatnonzero(self.length[:, 0] >= self.lengths)
        flights = [
            Flight(
                int(env),
                0,
                np.zeros((0, 3)),
                np.zeros(0),
                int(self.lengths[env]),
                float(env in self.winners),
                "finished",
                None,
                env in self.winners,
            )
            for env in ended
        ]
        self.length[ended] = 0
        return SimpleNamespace(flights=flights)


def fake_rollout(monkeypatch, lengths: list[int], winners: set[int]) -> None:
    monkeypatch.setattr(evaluate.Fleet, "simulator", lambda fleet, scenario, envs: None)
    monkeypatch.setattr(
        evaluate, "Rollout", lambda *args, **kwargs: FixedLengthRollout(lengths, winners)
    )


always_descend = None  # the fake rollout flies without a pilot


def test_short_episodes_are_not_favoured(monkeypatch):
    # environment 0 wins in 2 steps, environment 1 loses in 10. One environment running the
    # round-robin sequence 2, 10, 2, 10, ... fits 8 of each (96 steps) and a ninth short one.
    fake_rollout(monkeypatch, [2, 10], winners={0})
    result = run_test(always_descend, None, steps=100, envs=2)
    assert result.episodes == 17
    assert result.successes == 9
    assert result.reward == pytest.approx(9 / 17) and result.success == pytest.approx(9 / 17)
    # counting whatever ended in 50 steps per environment would give 25 wins in 30 episodes
    assert result.reward < 0.6


def test_no_counted_episode_ends_after_the_budget(monkeypatch):
    fake_rollout(monkeypatch, [7, 3, 5], winners={1})
    result = run_test(always_descend, None, steps=40, envs=3)
    # round robin 7, 3, 5, 7, 3, 5, 7: 37 steps, the next (3) would end at 40, still within
    assert result.episodes == 8
    assert result.episodes * result.mean_length == 40
    assert result.min_length == 3 and result.max_length == 7


def test_episodes_mode_takes_the_first_episodes_in_order(monkeypatch):
    fake_rollout(monkeypatch, [1, 50], winners={1})
    result = run_test(always_descend, None, episodes=4, envs=2)
    # order: 1, 50, 1, 50; one winner of length 50 per pair
    assert result.episodes == 4
    assert result.successes == 2
    assert result.mean_length == pytest.approx(25.5)


def test_an_episode_too_long_for_the_budget_gives_an_empty_result(monkeypatch):
    fake_rollout(monkeypatch, [30], winners={0})
    result = run_test(always_descend, None, steps=20, envs=1)
    assert result.episodes == 0 and result.reward == 0.0


def test_real_run_uses_at_most_the_budget_and_is_reproducible():
    scenario = ballooncomp.load_scenario("paper", vertical_speed=0.25)
    pilot = RandomPilot.of(scenario)
    first = run_test(pilot, scenario, steps=600, envs=5, seed=3)
    again = run_test(pilot, scenario, steps=600, envs=5, seed=3)
    assert first == again
    assert 0 < first.episodes * first.mean_length <= 600
    assert first.min_length >= 1
