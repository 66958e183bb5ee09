"""Held-out episodes: drawn from their own seeds, each one the planner flies, and the report."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from ballooncomp.cli import app
from ballooncomp.core.errors import UserError
from ballooncomp.pilots.planner import shortest_flight
from ballooncomp.scenario import load_scenario
from ballooncomp.train.held_out import held_out_episodes

MULTI_GOAL = Path(__file__).parents[2] / "examples" / "scenarios" / "multi_goal.yaml"
DRAWN = {
    "task.goal_area": {"low": [0.05, 0.5, 0.0], "high": [0.95, 0.5, 0.0]},
    "balloon.vertical_speed_range": [0.025, 0.25],
}


def test_held_out_episodes_are_fixed_draws_the_planner_flies():
    episodes = held_out_episodes(load_scenario("paper", **DRAWN), count=5, seed=1000)
    assert [e.seed for e in episodes] == sorted({e.seed for e in episodes})
    assert episodes[0].seed >= 1000
    for episode in episodes:
        assert episode.scenario.task.params.goal_area is None
        assert len(shortest_flight(episode.scenario)) == episode.plan_steps
    again = held_out_episodes(load_scenario("paper", **DRAWN), count=5, seed=1000)
    assert [e.scenario.to_dict() for e in again] == [e.scenario.to_dict() for e in episodes]


def test_goals_no_flight_reaches_are_refused_with_the_count_found():
    # The winds blow along x only: a goal off the balloon's line y = 0.5 is out of reach.
    unreachable = {"task.goal_area": {"low": [0.3, 0.8, 0.0], "high": [0.6, 0.9, 0.0]}}
    with pytest.raises(UserError, match="only 0 of 40 episodes"):
        held_out_episodes(load_scenario("paper", max_steps=20, **unreachable), count=2)


def test_eval_held_out_compares_the_agent_with_the_planner_and_random(tmp_path):
    out = tmp_path / "run"
    runner = CliRunner()
    trained = runner.invoke(
        app,
        [
            "train", "--curriculum", "custom", "--set", "curriculum.parameter=max_steps",
            "--set", "curriculum.values=[200]",
            "--set", "ppo.steps_per_iteration=200", "--set", "curriculum.max_iterations=1",
            "--set", "curriculum.test.steps=200", "--scenario", str(MULTI_GOAL),
            "--out", str(out), "--quiet", "--no-figure",
        ],
    )  # fmt: skip
    assert trained.exit_code == 0, trained.output
    result = runner.invoke(app, ["eval", str(out), "--held-out", "4"], env={"COLUMNS": "300"})
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "on 4 held-out episodes of multi_goal (seeds 1000–" in text
    assert "planner 1.000" in text and "random pilot" in text and "greedy success" in text


def test_held_out_needs_a_task_the_exhaustive_search_can_plan():
    # GBM drops a marker (an action of its own): its episodes cannot be planned by position.
    scenario = load_scenario("task:gbm", **{"balloon.vertical_speed_range": [0.1, 0.2]})
    with pytest.raises(UserError, match="Gordon Bennett Memorial has one"):
        held_out_episodes(scenario, count=2)


def test_a_curriculum_over_a_drawn_speed_is_refused():
    from ballooncomp.core.errors import ConfigError
    from ballooncomp.train.config import load_train_config

    with pytest.raises(ConfigError, match="curriculum.parameter: the scenario draws its vertical"):
        load_train_config(None, scenario=str(MULTI_GOAL))


def test_eval_held_out_refuses_flags_it_would_ignore(tmp_path):
    result = CliRunner().invoke(
        app, ["eval", str(tmp_path), "--held-out", "3", "--episodes", "5", "--greedy"]
    )
    assert result.exit_code == 2
    assert "drop --episodes, --greedy" in " ".join(result.output.split())
