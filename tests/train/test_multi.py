"""Training many balloons with one shared policy, and scoring them together."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

import ballooncomp
from ballooncomp.cli import app
from ballooncomp.envs.batch import BalloonBatch
from ballooncomp.envs.single import InvalidActionError
from ballooncomp.train import rundir
from ballooncomp.train.config import TrainConfig
from ballooncomp.train.ppo import Agent, Collector
from ballooncomp.train.runner import Trial


def test_finished_balloons_wait_for_their_world():
    batch = BalloonBatch(2, 3, "paper")
    batch.reset(seed=0)
    # World 0: balloon 0 descends out of the cube, the others climb; world 1 climbs.
    _, _, terminated, _, info = batch.step(np.array([0, 1, 1, 1, 1, 1]))
    assert terminated.tolist() == [True] + [False] * 5 and info["active"].all()
    batch.reset(options={"reset_mask": terminated})
    _, reward, terminated, truncated, info = batch.step(np.ones(6, dtype=int))
    assert info["active"].tolist() == [False] + [True] * 5  # balloon 0 waits
    assert reward[0] == 0 and not terminated[0] and not truncated[0]
    # Once every balloon of world 0 has ended, world 0 starts again; world 1 flies on.
    for _ in range(2):  # balloons 1 and 2 sink from z = 0.05 to the ground
        batch.step(np.array([1, 0, 0, 1, 1, 1]))
    _, _, terminated, _, _ = batch.step(np.array([1, 0, 0, 1, 1, 1]))  # and below it
    assert terminated.tolist() == [False, True, True, False, False, False]
    batch.reset(options={"reset_mask": terminated})
    assert batch.sim.world.steps.tolist() == [0, 5]
    _, _, _, _, info = batch.step(np.ones(6, dtype=int))
    assert info["active"].all()


@pytest.mark.parametrize("bad", [-1, 2])
def test_actions_outside_the_space_are_refused(bad):
    batch = BalloonBatch(2, 3, "paper")
    batch.reset(seed=0)
    before = batch.sim.world.coords.copy()
    actions = np.zeros(6, dtype=np.int64)
    actions[4] = bad
    with pytest.raises(InvalidActionError, match=rf"actions\[4\] = {bad} is outside"):
        batch.step(actions)
    assert np.array_equal(batch.sim.world.coords, before)  # nothing moved


def test_episode_lengths_count_only_flying_steps():
    # The episodes' lengths, with the running ones' steps so far, add up to the real transitions:
    # the steps a finished balloon spends waiting for its world belong to no episode.
    torch.manual_seed(0)
    batch = BalloonBatch(2, 3, ballooncomp.load_scenario("paper", vertical_speed=0.25))
    collector = Collector(batch, seed=0)
    policy = Agent(collector.observation.shape[1], 2, (8,), orthogonal=False).numpy_policy()
    rollout = collector.collect(policy, 6 * 40, np.random.default_rng(0))
    assert not rollout.valid.all()  # some balloons did wait
    lengths = sum(length for _, length, _ in rollout.episodes)
    assert rollout.valid.sum() == lengths + collector.episode_steps.sum()


def test_a_short_multi_balloon_training_run(tmp_path: Path):
    config = TrainConfig(
        preset="fast",
        balloons=4,
        ppo={"num_envs": 2, "steps_per_iteration": 400, "epochs": 3, "minibatch_size": 64},
        curriculum={"schedule": "custom", "values": [0.25], "max_iterations": 8},
        test={"steps": 1000, "envs": 10},
        seed=1,
    )
    summary = Trial(config, tmp_path / "run").run()
    assert summary["training_steps"] > 0
    # Waiting balloons' steps are not counted: at most 400 per iteration.
    assert summary["training_steps"] <= 400 * summary["task_list"][0]["iterations"]
    episodes = rundir.read_jsonl(tmp_path / "run" / rundir.TRAIN)
    assert any(e["reward"] > 0 for e in episodes)  # some balloon found the goal
    result = CliRunner().invoke(
        app, ["eval", str(tmp_path / "run"), "--episodes", "3"], env={"COLUMNS": "200"}
    )
    assert result.exit_code == 0, result.output
    assert "4 balloons together, 3 episodes" in result.output and "points mean" in result.output


def test_the_multi_balloon_example_prints_a_ranking(tmp_path: Path):
    example = Path(__file__).parents[2] / "examples" / "multi_balloon.py"
    result = subprocess.run(
        [sys.executable, str(example), "--out", str(tmp_path / "m.png")],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "balloon_0" in result.stdout and "points" in result.stdout
    assert (tmp_path / "m.png").stat().st_size > 10_000
