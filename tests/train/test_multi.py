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
from ballooncomp.envs.conventions import InvalidActionError
from ballooncomp.envs.rollout import Rollout
from ballooncomp.envs.simulator import Simulator
from ballooncomp.train import rundir
from ballooncomp.train.acting import AgentPilot
from ballooncomp.train.config import PPOConfig, TrainConfig
from ballooncomp.train.networks import GRUAgent, MLPAgent
from ballooncomp.train.ppo import PPO, Collector, collection_block, most_iteration_steps
from ballooncomp.train.runner import Trial


class Scripted:
    """A pilot replaying one row of actions per step for the whole E × N batch."""

    def __init__(self, rows):
        self.rows, self.step = [np.asarray(row) for row in rows], 0

    def act(self, view, rng):
        row = self.rows[min(self.step, len(self.rows) - 1)]
        self.step += 1
        return row


def test_finished_balloons_wait_for_their_world():
    sim = Simulator(ballooncomp.load_scenario("paper"), 2, 3)
    # World 0: balloon 0 descends out of the cube, the others climb; world 1 climbs.
    rows = [
        [0, 1, 1, 1, 1, 1],
        [1] * 6,
        [1, 0, 0, 1, 1, 1],
        [1, 0, 0, 1, 1, 1],
        [1, 0, 0, 1, 1, 1],
        [1] * 6,
    ]
    rollout = Rollout(sim, Scripted(rows), seed=0, record=False)
    step = rollout.step()
    assert step.outcome.terminated.reshape(-1).tolist() == [True] + [False] * 5
    assert step.active.all()
    step = rollout.step()
    assert step.active.tolist() == [False] + [True] * 5  # balloon 0 waits
    assert step.outcome.reward.reshape(-1)[0] == 0
    # Once every balloon of world 0 has ended, world 0 starts again; world 1 flies on.
    for _ in range(2):  # balloons 1 and 2 sink from z = 0.05 to the ground
        rollout.step()
    step = rollout.step()  # and below it
    assert step.outcome.terminated.reshape(-1).tolist() == [False, True, True, False, False, False]
    assert sim.world.steps.tolist() == [0, 5]
    assert rollout.step().active.all()


@pytest.mark.parametrize("bad", [-1, 2])
def test_actions_outside_the_space_are_refused(bad):
    sim = Simulator(ballooncomp.load_scenario("paper"), 2, 3)
    sim.reset(seed=0)
    before = sim.world.coords.copy()
    actions = np.zeros((2, 3), dtype=np.int64)
    actions[1, 1] = bad
    with pytest.raises(
        InvalidActionError, match=rf"action {bad} at \[1, 1\] is not in the action space"
    ):
        sim.step(actions)
    assert np.array_equal(sim.world.coords, before)  # nothing moved


def test_episode_lengths_count_only_flying_steps():
    # The episodes' lengths, with the running ones' steps so far, add up to the real transitions:
    # the steps a finished balloon spends waiting for its world belong to no episode.
    torch.manual_seed(0)
    sim = Simulator(ballooncomp.load_scenario("paper", vertical_speed=0.25), 2, 3)
    collector = Collector(sim, seed=0)
    policy = MLPAgent(sim.observation_size, sim.actions.nvec, (8,)).policy()
    samples = collector.collect(policy, 6 * 40, np.random.default_rng(0))
    assert not samples.valid.all()  # some balloons did wait
    lengths = sum(length for _, length, _, _ in samples.episodes)
    running = collector.rollout.length[collector.rollout.flying].sum()
    assert samples.valid.sum() == lengths + running


def test_an_iteration_holds_its_steps_in_real_transitions():
    # Balloons that wait for their world's last flight are no transitions: the collection
    # runs on until it holds the steps asked for, whatever the balloons per world.
    torch.manual_seed(0)
    sim = Simulator(ballooncomp.load_scenario("paper", vertical_speed=0.25), 1, 6)
    collector = Collector(sim, seed=0)
    policy = MLPAgent(sim.observation_size, sim.actions.nvec, (8,)).policy()
    rng = np.random.default_rng(0)
    for _ in range(3):
        samples = collector.collect(policy, 60, rng)
        assert not samples.valid.all()  # balloons waited: ten rows of six would not do
        assert 60 <= samples.valid.sum() < 60 + 6  # the last row adds at most one per slot
        assert samples.valid[:-1].sum() < 60  # and no row more than needed
        assert len(samples.rewards) == len(samples.observations) == len(samples.ended)


def test_one_balloon_per_world_collects_exactly_its_steps():
    # 60 steps of 3 worlds: 20 rows, the very observations and actions a rollout flies in them.
    scenario = ballooncomp.load_scenario("paper", vertical_speed=0.25)
    torch.manual_seed(0)
    sim = Simulator(scenario, 3, 1)
    policy = MLPAgent(sim.observation_size, sim.actions.nvec, (8,)).policy()
    samples = Collector(sim, seed=0).collect(policy, 60, np.random.default_rng(0))
    assert samples.valid.shape == (20, 3) and samples.valid.all()
    pilot = AgentPilot(policy)
    rollout = Rollout(Simulator(scenario, 3, 1), pilot, seed=0, record=False)
    rollout.rng = np.random.default_rng(0)
    steps = [rollout.step() for _ in range(20)]
    np.testing.assert_array_equal(samples.observations, [s.observation for s in steps])
    np.testing.assert_array_equal(samples.actions[..., 0], [s.actions for s in steps])


def test_a_recurrent_collection_comes_in_whole_sequences():
    config = PPOConfig(num_envs=1, steps_per_iteration=24, minibatch_size=4)
    block = collection_block(config, 6, recurrent=True)  # 4 rows of six slots: sequences of 4
    assert block == 4 and collection_block(config, 6, recurrent=False) == 1
    sim = Simulator(ballooncomp.load_scenario("paper", vertical_speed=0.25), 1, 6)
    agent = GRUAgent(sim.observation_size, sim.actions.nvec, hidden=(8, 8))
    collector = Collector(sim, seed=0, memory_size=agent.memory_size, block=block)
    learner, rng = PPO(agent, config.model_copy(update={"epochs": 1})), np.random.default_rng(0)
    for _ in range(3):
        samples = collector.collect(agent.policy(), 24, rng)
        assert len(samples.observations) % block == 0 and samples.valid.sum() >= 24
        assert samples.valid.sum() <= most_iteration_steps(config, 6, block)
        assert np.isfinite(learner.update(samples, rng)["policy_loss"])


def four_balloons(iterations: int, test: dict, **fields) -> TrainConfig:
    """A short run of 2 worlds × 4 balloons, 400 steps an iteration, on one stage."""
    return TrainConfig(
        preset="fast",
        balloons=4,
        ppo={"num_envs": 2, "steps_per_iteration": 400, "epochs": 3, "minibatch_size": 64},
        curriculum={
            "schedule": "custom",
            "values": [0.25],
            "max_iterations": iterations,
            "test": test,
        },
        seed=1,
        **fields,
    )


def test_a_short_multi_balloon_training_run(tmp_path: Path):
    config = four_balloons(8, {"steps": 1000, "envs": 10})
    summary = Trial(config, tmp_path / "run").run()
    assert summary.training_steps > 0
    # Each iteration holds 400 real transitions or a few more (its last row's, 2 × 4 slots);
    # waiting balloons' steps are not counted.
    iterations = summary.task_list[0].iterations
    assert 400 * iterations <= summary.training_steps <= (400 + 7) * iterations
    episodes = rundir.read_jsonl(tmp_path / "run" / rundir.TRAIN)
    assert any(e["success"] for e in episodes)  # some balloon found the goal
    # An episode's total_steps are the real transitions when it ended: every row adds some, so
    # the iteration's last value is shared only by episodes that ended in its last row (at most
    # one per slot), not by every episode that ended after the first 400 slot-steps.
    first = [e["total_steps"] for e in episodes if e["iteration"] == 1]
    assert first == sorted(first) and first.count(max(first)) <= 8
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


def test_an_agent_learning_its_rank_is_tested_on_its_result(tmp_path: Path):
    """On the rank reward every greedy test would earn 1 wherever it lands (alone, a field of
    one wins), so the tests judge the result the ranks are made of: 1 − distance on JDG."""
    scenario = ballooncomp.load_scenario("paper", **{"task.reward": "rank"})
    config = four_balloons(2, {"episodes": 3, "envs": 3}, scenario=scenario)
    Trial(config, tmp_path / "run").run()
    tests = [t for t in rundir.read_jsonl(tmp_path / "run" / "test.jsonl") if t["greedy"]]
    scored = [t for t in tests if t["median_result"] is not None]
    assert scored  # a fresh policy lands somewhere
    for test in scored:  # a greedy policy's flights here are one flight: one result
        assert test["reward"] == pytest.approx(1.0 - test["median_result"])
    # training itself is paid by rank: its checkpoints keep the scenario trained on
    checkpoint = rundir.load_checkpoint(rundir.checkpoint_path(tmp_path / "run", 1))
    assert checkpoint["scenario"]["task"]["reward"] == "rank"
    # and `eval` of the run tests it as its training did
    result = CliRunner().invoke(
        app, ["eval", str(tmp_path / "run"), "--episodes", "3"], env={"COLUMNS": "200"}
    )
    assert result.exit_code == 0, result.output
    greedy = next(line for line in result.output.splitlines() if "(greedy)" in line)
    assert f"test reward {tests[-1]['reward']:.3f}" in greedy, greedy
