"""The rules' "mark or best valid track point": JDG and HWZ from the closest logged position,
XDT from the furthest, MDT from its marker or its closest position after the minimum time; an
early MDT marker is invalid and the flight goes on. Each expected value is computed here from
the positions the flight logged, by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ballooncomp
from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots.scripted import searchable_by_states

UP, DOWN, DROP = 1, 0, 1


def fly(source: str, plan: list, **overrides) -> tuple[Simulator, list[np.ndarray]]:
    """Fly ``plan`` (one action per step) until the flight ends; the positions it logged."""
    sim = Simulator(ballooncomp.load_scenario(source, **overrides), 1, 1)
    sim.reset(seed=0)
    logged = []
    for action in plan:
        outcome = sim.step(np.array([[action]]))
        if outcome.terminated.any() or outcome.truncated.any():
            break
        logged.append(sim.world.coords[:, 0, 0].copy())
    return sim, logged


def test_jdg_measures_the_closest_track_point_not_the_landing():
    # 12 climbs and a descent: the flight comes closest at its first step (0.113), rises, turns
    # back lower down and lands at x = 0.57, 0.17 from the goal.
    sim, logged = fly("paper", [UP] * 12 + [DOWN] * 30)
    assert sim.world.landed[0, 0]
    goal = (0.4, 0.5, 0.0)
    landing = math.dist(sim.world.landing[:, 0, 0], goal)
    closest = min(math.dist(point, goal) for point in logged)
    assert closest < landing - 0.04
    assert sim.results()[0, 0] == pytest.approx(closest)
    assert sim.episode_reward[0, 0] == 0.0  # the sparse reward is the paper's: no goal, no pay


def test_hwz_measures_the_closest_track_point_to_any_goal():
    source = "task:hwz"
    sim, logged = fly(source, [UP] * 12 + [DOWN] * 30)
    goals = [(0.4, 0.5, 0.0), (0.3, 0.5, 0.0)]
    closest = min(math.dist(point, goal) for point in logged for goal in goals)
    landing = min(math.dist(sim.world.landing[:, 0, 0], goal) for goal in goals)
    assert closest < landing
    assert sim.results()[0, 0] == pytest.approx(closest)


def test_xdt_measures_the_furthest_track_point_within_the_time():
    # up into the westward layer to x = 0.26, then down into the eastward one and back to 0.46
    plan = [UP] * 14 + [DOWN] * 14 + [UP, DOWN] * 5
    sim, logged = fly("task:xdt", plan, **{"task.time_limit": len(plan)})
    launch = sim.world.start_coords[:2, 0, 0]
    flown = [math.dist(point[:2], launch) for point in logged]
    last = math.dist(sim.world.last_point()[:2, 0, 0], launch)
    assert max(flown) > last + 0.05  # it came back: the furthest point is not the last
    assert sim.results()[0, 0] == pytest.approx(max([*flown, last]))


def test_an_early_mdt_marker_is_invalid_and_the_flight_goes_on():
    # the reference MDT: min_steps 40; a marker at step 1 is no mark, the flight continues
    hover = [(UP, 0), (DOWN, 0)] * 25  # between z = 0 and 0.025: it never lands
    plan = [(UP, DROP), *hover[1:50], (DOWN, DROP), *hover[:10]]
    sim = Simulator(ballooncomp.load_scenario("task:mdt"), 1, 1)
    sim.reset(seed=0)
    reference = sim.world.start_coords[:2, 0, 0].copy()
    late = []
    for step, (vertical, task) in enumerate(plan, start=1):
        outcome = sim.step(np.array([[[vertical, task]]]))
        if step == 1:
            assert not outcome.terminated[0, 0] and sim.task.marks.none_made()
        if step >= 40:
            late.append(math.dist(sim.world.last_point()[:2, 0, 0], reference))
        if outcome.terminated[0, 0]:
            break
    assert step == 51  # the marker after the minimum time ends the flight
    marker = math.dist(sim.task.marks.mark(0)[:2, 0, 0], reference)
    assert sim.results()[0, 0] == pytest.approx(min([marker, *late[:-1]]))


def test_an_mdt_flight_without_a_valid_marker_is_measured_from_its_track():
    plan = [(UP, 0), (DOWN, 0)] * 23  # east 0.01 a step: 0.46 away after 46 steps
    sim = Simulator(ballooncomp.load_scenario("task:mdt", max_steps=len(plan)), 1, 1)
    sim.reset(seed=0)
    reference = sim.world.start_coords[:2, 0, 0].copy()
    late = []
    for step, (vertical, task) in enumerate(plan, start=1):
        sim.step(np.array([[[vertical, task]]]))
        if step >= 40:
            late.append(math.dist(sim.world.last_point()[:2, 0, 0], reference))
    assert sim.task.marks.none_made() and not sim.world.left_cube[0, 0]
    assert sim.results()[0, 0] == pytest.approx(min(late)) == pytest.approx(0.4)


def test_an_mdt_flight_that_lands_before_the_minimum_time_has_no_result():
    sim = Simulator(ballooncomp.load_scenario("task:mdt"), 1, 1)
    sim.reset(seed=0)
    for vertical in (UP, DOWN, DOWN):  # up to 0.025, down to the floor and through it
        sim.step(np.array([[[vertical, 0]]]))
    assert sim.world.landed[0, 0] and sim.world.steps[0] < 40
    assert math.isnan(sim.results()[0, 0])


def test_the_best_track_point_is_result_only_state():
    """Saved with the task (a resume keeps it) but not part of what a verdict reads: the
    planner's exhaustive search still takes JDG, HWZ and XDT."""
    sim, _ = fly("paper", [UP] * 12 + [DOWN] * 3)
    state = sim.task.state()
    assert set(state) == {"closest"} and sim.task.verdict_state() == {}
    for source in ("paper", "task:hwz", "task:xdt"):
        assert searchable_by_states(ballooncomp.load_scenario(source))
    saved, rngs = sim.state()
    result = sim.results()[0, 0]
    other = Simulator(ballooncomp.load_scenario("paper"), 1, 1)
    other.reset(seed=5)
    other.restore(saved, rngs)
    assert other.results()[0, 0] == result
    sim.reset(seed=0)  # a new episode forgets the last one's track
    assert np.isnan(sim.task.closest.values).all()


def test_an_mdt_marker_beats_the_track_where_it_is_closer():
    # the marker falls where the step started: dropped at step 40 it lies at step 39's x, a point
    # the track cannot give (before the minimum time); drifting east, it is the closest
    hover = [(UP, 0), (DOWN, 0)] * 20
    plan = [*hover[:39], (hover[39][0], DROP)]
    sim = Simulator(ballooncomp.load_scenario("task:mdt"), 1, 1)
    sim.reset(seed=0)
    reference = sim.world.start_coords[:2, 0, 0].copy()
    for vertical, task in plan:
        sim.step(np.array([[[vertical, task]]]))
    marker = math.dist(sim.task.marks.mark(0)[:2, 0, 0], reference)
    track = math.dist(sim.world.coords[:2, 0, 0], reference)
    assert marker == pytest.approx(0.39) and track == pytest.approx(0.40)
    assert sim.results()[0, 0] == pytest.approx(marker)


def test_an_mdt_landing_is_timed_by_its_own_flight_not_its_neighbours():
    """Two balloons of one environment: the first lands at step 3, the second flies past the
    minimum time; the first still has no result (it landed before the minimum time)."""
    sim = Simulator(ballooncomp.load_scenario("task:mdt"), 1, 2)
    sim.reset(seed=0)
    for step in range(45):
        first = (UP, DOWN, DOWN)[step] if step < 3 else DOWN
        second = UP if step % 2 == 0 else DOWN
        sim.step(np.array([[[first, 0], [second, 0]]]))
    assert sim.world.landed[0, 0] and not sim.world.landed[0, 1]
    results = sim.results()[0]
    assert math.isnan(results[0]) and not math.isnan(results[1])


def test_a_track_point_out_of_the_scoring_period_does_not_count():
    rules = {"scoring_period": {"start": 10, "end": 150}}
    sim = Simulator(ballooncomp.load_scenario("paper", rules=rules), 1, 1)
    sim.reset(seed=0)
    goal, closest = (0.4, 0.5, 0.0), math.inf
    for step, action in enumerate([UP] * 12 + [DOWN] * 30, start=1):
        outcome = sim.step(np.array([[action]]))
        if outcome.terminated[0, 0]:
            closest = min(closest, math.dist(sim.world.landing[:, 0, 0], goal))
            break
        if step >= 10:
            closest = min(closest, math.dist(sim.world.coords[:, 0, 0], goal))
    first = math.dist((0.51, 0.5, 0.025), goal)  # step 1's point: closer, but too early
    assert first < closest
    assert sim.results()[0, 0] == pytest.approx(closest)
