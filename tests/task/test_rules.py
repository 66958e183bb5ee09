"""Rule modifiers on any task: prohibited zones, the scoring period, altitude limits."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import ballooncomp
from ballooncomp.core.errors import ConfigError
from ballooncomp.envs.simulator import Simulator
from ballooncomp.testing import check_task

UP, DOWN, DROP = 1, 0, 1


def sim_with(rules: dict, task: str = "paper", balloons: int = 1, **overrides) -> Simulator:
    source = task if task == "paper" else f"task:{task}"
    sim = Simulator(ballooncomp.load_scenario(source, rules=rules, **overrides), 1, balloons)
    sim.reset(seed=0)
    return sim


def hover(sim: Simulator, steps: int, drop_at: int | None = None) -> None:
    for step in range(steps):
        vertical = UP if step % 2 == 0 else DOWN
        if sim.actions.task > 1:
            action = np.array([[[vertical, DROP if step == drop_at else 0]]])
        else:
            action = np.array([[vertical]])
        sim.step(np.repeat(action, sim.num_balloons, axis=1))


ZONE = {"kind": "cylinder", "center": [0.55, 0.5], "radius": 0.02}


def test_entering_a_no_result_zone_voids_the_flight():
    sim = sim_with({"prohibited_zones": [ZONE]})  # JDG: hovering east passes x = 0.55
    hover(sim, 3)
    assert not math.isnan(sim.results()[0, 0])
    hover(sim, 3)  # x = 0.56: inside since 0.53
    assert math.isnan(sim.results()[0, 0])
    assert sim.task.flight_record(0, 0)["infringements"] == ["prohibited zone 1"]


def test_a_zone_with_a_ceiling_is_flown_over():
    low = {**ZONE, "ceiling": 0.01}  # z 0.025 after every climb, 0 after every descent
    sim = sim_with({"prohibited_zones": [low]})
    sim.step(np.array([[UP]]))
    sim.step(np.array([[UP]]))  # x 0.52, z 0.05
    for _ in range(4):  # up and down between 0.05 and 0.075: over the zone
        sim.step(np.array([[DOWN]]))
        sim.step(np.array([[UP]]))
    assert not sim.task.infringed.any()


def test_points_and_result_penalties():
    points = sim_with(
        {"prohibited_zones": [{**ZONE, "penalty": "points", "amount": 250}]}, balloons=2
    )
    hover(points, 6)
    assert points.task.penalties(points.world)[0].tolist() == [250.0, 250.0]
    # both balloons flew the same: both win 1000, less 250
    assert points.standings().points.tolist() == [750.0, 750.0]
    deduction = sim_with({"prohibited_zones": [{**ZONE, "penalty": "result", "amount": 0.1}]})
    closest = math.inf  # JDG's result: the closest track point to the goal (0.4, 0.5, 0)
    for step in range(6):  # hover(deduction, 6), one step at a time
        deduction.step(np.array([[UP if step % 2 == 0 else DOWN]]))
        x, y, z = deduction.world.coords[:, 0, 0]
        closest = min(closest, math.dist((x, y, z), (0.4, 0.5, 0.0)))
    assert deduction.results()[0, 0] == pytest.approx(closest + 0.1)


def test_a_larger_is_better_result_loses_the_deduction():
    rules = {"prohibited_zones": [{**ZONE, "penalty": "result", "amount": 0.05}]}
    sim = sim_with(rules, task="xdi")
    hover(sim, 26, drop_at=25)  # 0.25 from the launch, through the zone
    assert sim.results()[0, 0] == pytest.approx(0.25 - 0.05)


def test_a_penalty_without_an_amount_is_refused():
    with pytest.raises(ConfigError, match=r"rules.prohibited_zones\[0\].amount: is 0"):
        ballooncomp.load_scenario(
            "paper", rules={"prohibited_zones": [{**ZONE, "penalty": "points"}]}
        )


def test_the_scoring_period_ignores_marks_outside_it():
    sim = sim_with({"scoring_period": {"start": 10, "end": 30}}, task="gbm")
    sim.step(np.array([[[UP, DROP]]]))  # step 1: before the period, the marker stays on board
    assert not sim.task.inner.marks.made.any() and sim.world.alive[0, 0]
    late = sim_with({"scoring_period": {"start": 0, "end": 5}}, task="xdt")
    hover(late, 100)  # XDT ends at step 100, after the period: no result
    assert math.isnan(late.results()[0, 0])


def test_the_altitude_rule():
    sim = sim_with({"altitude": {"max": 0.1}})
    for _ in range(5):
        sim.step(np.array([[UP]]))  # z 0.125
    assert math.isnan(sim.results()[0, 0])
    assert not sim.success()[0, 0]


def test_zones_in_the_observation_and_the_drawing():
    scenario = ballooncomp.load_scenario(
        "paper", rules={"prohibited_zones": [ZONE], "observe_zones": True}
    )
    env = gymnasium.make(ballooncomp.GENERIC_ID, scenario=scenario)
    observation, _ = env.reset(seed=0)
    assert observation["prohibited_zones"].tolist() == pytest.approx(
        [0.0, 0.55, 0.5, 0.02, 0.0, 0.0, 1.0]
    )
    drawing = env.unwrapped.sim.task.drawing()
    assert [area.role for area in drawing.areas] == ["prohibited"]


def test_a_task_under_rules_still_conforms():
    rules = {
        "prohibited_zones": [
            ZONE,
            {
                "kind": "box",
                "low": [0, 0, 0.6],
                "high": [1, 1, 1],
                "penalty": "points",
                "amount": 100,
            },
        ],
        "observe_zones": True,
        "scoring_period": {"start": 2, "end": 150},
        "altitude": {"min": 0.01, "start": 20, "end": 40},
    }
    check_task("jdm", scenario=ballooncomp.load_scenario("paper", rules=rules))


def test_a_task_under_rules_drops_markers_with_its_own_marker_action(monkeypatch):
    sim = sim_with({"prohibited_zones": [ZONE]}, task="xdi")
    assert sim.task.marker_action == 1  # the catalogue's convention, through the wrapper
    monkeypatch.setattr(type(sim.task.inner), "marker_action", property(lambda self: 0))
    assert sim.task.marker_action == 0  # a task that means otherwise is heard under rules too
