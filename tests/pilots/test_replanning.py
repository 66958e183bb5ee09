"""Pilots for a wind that is not the briefing: the planner open loop on the briefing, the
oracle on the truth, the MPC pilot on the briefing corrected by the wind it felt."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from ballooncomp.cli import app
from ballooncomp.core.errors import UserError
from ballooncomp.envs.rollout import Rollout
from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots.by_name import make_pilot
from ballooncomp.pilots.episodes import fly_pilot
from ballooncomp.pilots.replanning import MPCPilot
from ballooncomp.scenario import load_scenario
from ballooncomp.world import World

PERTURBED = {"rotation_deg": 15, "speed_scale": [0.8, 1.2], "layer_rotation_deg": 10}


def perturbed(**fields):
    return load_scenario("paper", wind_randomization=PERTURBED, **fields)


def flights(scenario, pilot: str, count: int = 6, seed: int = 100):
    sim = Simulator(scenario, count, 1)
    done = Rollout(sim, make_pilot(pilot, scenario), seed=seed, restart=False).run(count)
    return sorted(done, key=lambda flight: flight.env)


@pytest.mark.parametrize("drift", [0.0, 30.0])
def test_an_episodes_wind_flies_as_drawn_in_a_world_without_draws(drift):
    scenario = load_scenario("paper", wind_randomization={**PERTURBED, "drift_deg": drift})
    sim = Simulator(scenario, 3, 1)
    sim.reset(seed=4)
    alone = World(sim.world.episode_wind(2), max_steps=scenario.max_steps)
    alone.reset(slice(None), np.array(scenario.balloon.start), scenario.balloon.vertical_speed)
    for step in range(60):
        actions = np.full((3, 1), step // 7 % 2, dtype=np.intp)
        sim.world.step(actions)
        alone.step(actions[:1])
        assert np.array_equal(alone.coords[:, 0], sim.world.coords[:, 2]), step


def test_in_a_known_wind_the_three_planners_fly_the_same_flight():
    scenario = load_scenario("paper")
    paths = {name: flights(scenario, name, count=2) for name in ("planner", "oracle", "mpc")}
    for name, flown in paths.items():
        assert [flight.success for flight in flown] == [True, True], name
        np.testing.assert_array_equal(flown[0].actions, paths["planner"][0].actions)


def test_the_mpc_pilot_corrects_the_briefing_where_it_flew_by_what_it_felt():
    """The briefing is the unperturbed grid; the truth is turned. After the flight, the
    correction at each station the balloon flew through is exactly truth minus briefing, and
    nothing elsewhere."""
    scenario = perturbed(wind_observation="forecast")
    sim = Simulator(scenario, 1, 1)
    pilot = MPCPilot(scenario)
    rollout = Rollout(sim, pilot, seed=3, restart=False)
    visited = set()
    while rollout.flying.any():
        before = sim.world.coords[:, 0, :].copy()
        rollout.step()
        if sim.world.alive[0, 0]:  # the pilot learns from a step when asked for the next
            visited.add(int(sim.world.wind.nearest(before)[0]))
    correction = pilot._flights[0].correction
    truth, briefing = sim.world.tables[0], scenario.build_wind().table
    flown = sorted(visited)
    np.testing.assert_allclose(correction[flown], (truth - briefing)[flown], atol=1e-12)
    untouched = np.setdiff1d(np.arange(len(truth)), flown)
    assert np.all(correction[untouched] == 0)


def test_on_drawn_winds_the_oracle_and_mpc_land_where_the_open_loop_planner_does():
    """A seeded regression check, not a law (a replan may choose a flight that fails where
    the first plan would not; the searches are capped): what docs/uncertainty.md reports."""
    scenario = perturbed(wind_observation="forecast")
    success = {
        name: [f.success for f in flights(scenario, name)] for name in ("planner", "mpc", "oracle")
    }
    for name in ("mpc", "oracle"):
        assert all(
            other for own, other in zip(success["planner"], success[name], strict=True) if own
        )
    assert sum(success["oracle"]) > sum(success["planner"])  # these truths need another flight


def test_the_mpc_pilot_refuses_a_task_whose_flight_carries_state():
    with pytest.raises(UserError, match="task 'mdt' carries a flight state its verdicts read"):
        make_pilot("mpc", load_scenario("task:mdt"))


def test_eval_pilot_flies_episode_i_with_seed_plus_i():
    scenario = perturbed()
    report = fly_pilot(scenario, "planner", 4, seed=10)
    for number, flight in enumerate(report.flights):
        alone = flights(scenario, "planner", count=1, seed=10 + number)[0]
        assert (flight.success, flight.steps) == (alone.success, alone.steps)
    result = CliRunner().invoke(
        app, ["eval", "--pilot", "planner", "--scenario", "paper", "--episodes", "3"]
    )
    assert result.exit_code == 0, result.output
    assert "pilot planner on paper: success rate 1.000 (3 of 3 episodes, seeds 0 to 2)" in (
        " ".join(result.output.split())
    )


def test_the_analogue_day_example_briefs_one_may_sounding_and_flies_another():
    """examples/scenarios/forecast.yaml: the oracle lands within the radius, the open-loop
    planner on the 1999 briefing does not (docs/uncertainty.md's table)."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "scenarios" / "forecast.yaml"
    scenario = load_scenario(path)
    briefed, flown = scenario.build_forecast().wind.table, scenario.build_wind().table
    assert briefed.shape == flown.shape and not np.allclose(briefed, flown)
    assert fly_pilot(scenario, "oracle", 1).successes == 1
    assert fly_pilot(scenario, "planner", 1).successes == 0


def test_a_balloon_whose_flight_ended_keeps_what_it_felt_last():
    scenario = load_scenario("paper", felt_steps=2, start=[0.5, 0.5, 0.02])
    sim = Simulator(scenario, 1, 2)
    sim.reset(seed=0)
    sim.step(np.array([[0, 1]]))  # balloon 0 sinks through the floor and lands; 1 climbs
    assert not sim.world.alive[0, 0] and sim.world.alive[0, 1]
    landed = sim.world.felt[:, :, 0, 0].copy()
    for _ in range(3):
        sim.step(np.array([[0, 1]]))
    np.testing.assert_array_equal(sim.world.felt[:, :, 0, 0], landed)
    assert sim.world.felt[0, 2, 0, 1] > sim.world.felt[1, 2, 0, 1]  # the other goes on climbing


def test_the_mpc_pilot_plans_the_launch_once(monkeypatch):
    import ballooncomp.pilots.replanning as replanning

    scenario = perturbed(wind_observation="forecast")
    pilot = MPCPilot(scenario)
    calls = []
    original = replanning.plan_in

    def counted(*args, **kwargs):
        calls.append(kwargs.get("first_step", 0))
        return original(*args, **kwargs)

    monkeypatch.setattr(replanning, "plan_in", counted)
    Rollout(Simulator(scenario, 4, 1), pilot, seed=0, restart=False).run(4)
    assert calls.count(0) == 1  # four launches, one plan of the briefing
    assert len(calls) > 1  # and replans from where the balloons were


@pytest.mark.parametrize(("name", "gap"), [("mpc", 10), ("mpc-every-step", 1)])
def test_the_mpc_pilots_replan_at_most_every_their_interval(monkeypatch, name, gap):
    import ballooncomp.pilots.replanning as replanning

    scenario = perturbed(wind_observation="forecast")
    steps = []
    original = replanning.plan_in

    def counted(*args, **kwargs):
        steps.append(kwargs.get("first_step", 0))
        return original(*args, **kwargs)

    monkeypatch.setattr(replanning, "plan_in", counted)
    Rollout(Simulator(scenario, 1, 1), make_pilot(name, scenario), seed=0, restart=False).run(1)
    replans = [step for step in steps if step > 0]
    assert replans and min(np.diff([0, *replans])) >= gap
    if gap == 1:  # news at some step after the last replan: it replans at once, not 10 later
        assert any(b - a < 10 for a, b in zip([0, *replans], replans, strict=False))


def test_the_hesitation_waltz_example_is_flown_by_every_pilot_on_the_forecast():
    """examples/scenarios/forecast_hwz.yaml, the second task of docs/uncertainty.md's trained
    agents: the MPC pilot replans it (its flight state is the balloon's), and on the first
    drawn days the oracle lands near a goal on each, the open-loop planner on none."""
    from pathlib import Path

    folder = Path(__file__).resolve().parents[2] / "examples" / "scenarios"
    scenario = load_scenario(folder / "forecast_hwz.yaml")
    assert scenario.task.id == "hwz" and scenario.felt_memory == 8
    oracle = fly_pilot(scenario, "oracle", 4, seed=1000)
    planner = fly_pilot(scenario, "planner", 4, seed=1000)
    mpc = fly_pilot(scenario, "mpc", 4, seed=1000)
    assert oracle.successes == 4 and planner.successes == 0
    assert mpc.episodes == 4  # flown, not refused: HWZ's flight state is the balloon's
    for name in ("forecast_sounding.yaml", "forecast_thermal.yaml"):  # the agents' memory
        assert load_scenario(folder / name).felt_memory == 8


def test_over_a_launch_area_each_balloon_flies_the_plan_of_its_own_launch():
    # Each of four balloons (two worlds of two) launches at its own drawn point; every planning
    # pilot flies it as it flies the scenario launched from that point alone (in this known
    # wind, the planner's flight, which succeeds).
    scenario = load_scenario(
        "paper", **{"balloon.launch_area": {"low": [0.49, 0.49, 0.0], "high": [0.51, 0.51, 0.0]}}
    )
    for name in ("planner", "oracle", "mpc"):
        sim = Simulator(scenario, 2, 2)
        flown = Rollout(sim, make_pilot(name, scenario), seed=5, restart=False).run_each()
        assert len({tuple(flight.positions[0]) for flight in flown}) == 4  # four launch points
        assert len({flight.actions.tobytes() for flight in flown}) > 1  # which need other plans
        for flight in flown:
            alone = load_scenario(
                scenario,
                **{"balloon.start": flight.positions[0].tolist(), "balloon.launch_area": None},
            )
            own = flights(alone, "planner", count=1)[0]
            assert flight.success and own.success, name
            np.testing.assert_array_equal(flight.actions, own.actions)


@pytest.mark.parametrize("name", ["planner", "oracle", "mpc"])
def test_a_launch_area_with_other_draws_is_refused_before_any_flight(name):
    scenario = load_scenario(
        "paper",
        **{
            "balloon.launch_area": {"low": [0.49, 0.49, 0.0], "high": [0.51, 0.51, 0.0]},
            "balloon.vertical_speed_range": [0.02, 0.03],
        },
    )
    with pytest.raises(UserError, match="planning needs one vertical speed"):
        make_pilot(name, scenario)
