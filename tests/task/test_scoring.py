"""Competition scoring on hand-computed fields (docs/paper.md §6)."""

from __future__ import annotations

import numpy as np
import pytest

from ballooncomp.task.scoring import rank_results, score

NAN = float("nan")


def test_a_small_field_with_a_balloon_without_result():
    # P = 4, A = 3, M = 2; W = 0.1, RM = 0.2, SM = round(1000 · 3 / 4) = 750.
    scores = score(np.array([0.1, 0.3, 0.2, NAN]), "smaller")
    assert scores.rank.tolist() == [1, 3, 2, 0]
    # rank 1: 1000; rank 2 (= M): 1000 − 250 · 1 = 750; rank 3 > M: round(1000 · 2 / 4) = 500;
    # group B: round(1000 · (5 − 3) / 4) − 200 = 300.
    assert scores.points.tolist() == [1000, 500, 750, 300]
    assert scores.group.tolist() == ["A", "A", "A", "B"]


def test_ties_share_the_rank_and_the_points_by_result():
    # P = 5, M = 3; W = 0.1, RM = 0.2, SM = round(1000 · 3 / 5) = 600.
    scores = score(np.array([0.1, 0.2, 0.2, 0.4, 0.5]), "smaller")
    assert scores.rank.tolist() == [1, 2, 2, 4, 5]
    assert scores.points.tolist() == [1000, 600, 600, 400, 200]


def test_ties_below_the_median_average_their_places_points():
    # P = 4, M = 2; places 3 and 4 would get 500 and 250: the tied pair gets 375 each.
    scores = score(np.array([0.1, 0.2, 0.3, 0.3]), "smaller")
    assert scores.rank.tolist() == [1, 2, 3, 3]
    assert scores.points.tolist() == [1000, 750, 375, 375]


def test_larger_is_better_for_distance_tasks():
    # P = 3, M = 2; SM = round(1000 · 2 / 3) = 667; place 3: round(1000 / 3) = 333.
    scores = score(np.array([0.5, 0.3, 0.1]), "larger")
    assert scores.rank.tolist() == [1, 2, 3]
    assert scores.points.tolist() == [1000, 667, 333]


def test_fewer_than_half_with_a_result_moves_the_median():
    # A = 1 < P / 2, so M = A = 1: the only result wins 1000; group B: round(1000 · 4 / 4) − 200.
    scores = score(np.array([0.1, NAN, NAN, NAN]), "smaller")
    assert scores.points.tolist() == [1000, 800, 800, 800]


def test_nobody_with_a_result_and_those_who_did_not_fly():
    scores = score(np.array([NAN, NAN, NAN]), "smaller", flew=np.array([True, True, False]))
    assert scores.points.tolist() == [500, 500, 0]
    assert scores.group.tolist() == ["B", "B", "C"]
    assert scores.rank.tolist() == [0, 0, 0]


def test_group_c_scores_nothing_even_with_a_result_recorded():
    scores = score(np.array([0.1, 0.2]), "smaller", flew=np.array([True, False]))
    assert scores.points.tolist() == [1000, 0]


def test_equal_results_all_win():
    assert score(np.array([0.2, 0.2, 0.2]), "smaller").points.tolist() == [1000, 1000, 1000]


@pytest.mark.parametrize("better", ["smaller", "larger"])
def test_ranks_are_competition_ranks(better):
    results = np.array([3.0, 1.0, 2.0, 1.0, NAN])
    expected = [4, 1, 3, 1, 0] if better == "smaller" else [1, 3, 2, 3, 0]
    assert rank_results(results, better).tolist() == expected


def test_normalised_points_are_a_reward_scale():
    assert score(np.array([0.1, 0.3, 0.2, NAN]), "smaller").normalised().tolist() == [
        1.0,
        0.5,
        0.75,
        0.3,
    ]


def test_the_worked_example_of_the_docs():
    scores = score(np.array([0.10, 0.20, 0.20, 0.40, NAN]), "smaller")
    assert (scores.rank.tolist(), scores.points.tolist()) == (
        [1, 2, 2, 4, 0],
        [1000, 600, 600, 400, 200],
    )
