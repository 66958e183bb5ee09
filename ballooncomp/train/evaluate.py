"""Testing agents: the paper's test, vectorised, and the agent-version × task matrix.

The paper tests for 5000 steps in one fresh environment with the stochastic policy and reports
the mean reward of the episodes completed in those steps (a success rate for JDG). Here the same
5000 steps are spread over ``envs`` fresh environments side by side (25 by default). Their episodes
are read in an order that does not depend on episode length, so the statistic is the one
environment's statistic, without favouring short episodes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ballooncomp.envs.vector import BalloonVectorEnv
from ballooncomp.scenario import Scenario
from ballooncomp.train.ppo import NumpyPolicy, flatten_observation

#: a policy for testing: flat observations (E, D) and a generator → actions (E,)
Actor = Callable[[np.ndarray, np.random.Generator], np.ndarray]


@dataclass(frozen=True)
class TestResult:
    """The mean episode reward over completed episodes, with episode statistics."""

    __test__ = False  # not a pytest test class, despite the name

    reward: float
    episodes: int
    mean_length: float
    min_length: int
    max_length: int
    successes: int  # episodes with a positive reward

    def to_dict(self) -> dict:
        return asdict(self)


def actor_of(policy: NumpyPolicy | None, greedy: bool, num_actions: int) -> Actor:
    """A test actor: the policy (sampled or greedy), or uniform random for ``None`` (version 0)."""
    if policy is None:
        return lambda flat, rng: rng.integers(num_actions, size=len(flat))
    return lambda flat, rng: policy.act(flat, rng, greedy)


def run_test(
    actor: Actor,
    scenario: Scenario,
    *,
    steps: int = 5000,
    envs: int = 25,
    seed: int = 0,
    episodes: int | None = None,
) -> TestResult:
    """Test ``actor`` on ``scenario``: ``steps`` steps in all, or until ``episodes`` episodes end.

    Episodes from the ``envs`` side-by-side environments are put in round-robin order (episode
    ``j`` of environment ``i`` at position ``j * envs + i``), an order that does not depend on how
    long they are, and read like one environment's run: the episodes that end within ``steps``
    steps count. With ``episodes``, the first that many count, however many steps that takes.
    """
    envs = min(envs, steps) if episodes is None else min(envs, episodes)
    vector = BalloonVectorEnv(envs, scenario, autoreset_mode="disabled")
    observation, _ = vector.reset(seed=seed)
    flat = flatten_observation(observation)
    rng = np.random.default_rng([seed, 1])
    reward_sum, length = np.zeros(envs), np.zeros(envs, dtype=np.int64)
    ended_episodes: list[list[tuple[float, int]]] = [[] for _ in range(envs)]
    counted: list[tuple[float, int]] = []
    steps_used = 0  # steps of the counted episodes, in round-robin order
    while True:
        observation, reward, terminated, truncated, _ = vector.step(actor(flat, rng))
        reward_sum += reward
        length += 1
        ended = terminated | truncated
        flat = flatten_observation(observation)
        if ended.any():
            for env in np.flatnonzero(ended):
                ended_episodes[env].append((float(reward_sum[env]), int(length[env])))
            reward_sum[ended], length[ended] = 0.0, 0
            observation, _ = vector.reset(options={"reset_mask": ended})
            flat = flatten_observation(observation)
        # advance through the round-robin order as far as episodes have ended
        while True:
            env, index = len(counted) % envs, len(counted) // envs
            if episodes is not None and len(counted) == episodes:
                return _summary(counted)
            if index >= len(ended_episodes[env]):
                break
            episode = ended_episodes[env][index]
            if episodes is None and steps_used + episode[1] > steps:
                return _summary(counted)
            counted.append(episode)
            steps_used += episode[1]
        # the next episode in order is still running: stop once it can no longer end in time
        if episodes is None and steps_used + length[env] > steps:
            return _summary(counted)


def _summary(episodes: list[tuple[float, int]]) -> TestResult:
    if not episodes:
        return TestResult(0.0, 0, 0.0, 0, 0, 0)
    rewards = np.array([reward for reward, _ in episodes])
    lengths = np.array([length for _, length in episodes])
    return TestResult(
        reward=float(rewards.mean()),
        episodes=len(episodes),
        mean_length=float(lengths.mean()),
        min_length=int(lengths.min()),
        max_length=int(lengths.max()),
        successes=int(np.sum(rewards > 0)),
    )


def version_task_matrix(
    policies: dict[int, NumpyPolicy | None],
    tasks: dict[int, Scenario],
    *,
    num_actions: int,
    steps: int = 5000,
    envs: int = 25,
    seed: int = 0,
    greedy: bool = False,
) -> np.ndarray:
    """Test reward of each agent version (rows, 0 = random) on each task (columns).

    The paper's Figure 5: ``policies`` maps version → policy (``None``: the random agent),
    ``tasks`` maps task number → scenario. Rows and columns follow the keys' sorted order.
    """
    versions: Sequence[int] = sorted(policies)
    numbers: Sequence[int] = sorted(tasks)
    matrix = np.zeros((len(versions), len(numbers)))
    for row, version in enumerate(versions):
        actor = actor_of(policies[version], greedy, num_actions)
        for column, number in enumerate(numbers):
            matrix[row, column] = run_test(
                actor, tasks[number], steps=steps, envs=envs, seed=seed + number
            ).reward
    return matrix


def load_policy(run: Path, version: int | None = None) -> tuple[NumpyPolicy, dict[str, Any]]:
    """Agent version ``version`` of a run (the last when None) as a policy, and its checkpoint."""
    from ballooncomp.train import rundir
    from ballooncomp.train.ppo import Agent

    run = rundir.require_run(run)
    available = rundir.versions(run)
    if not available:
        raise rundir.RunDirectoryError(
            f"{run} has no agent checkpoints yet (checkpoints/ is empty)"
        )
    version = available[-1] if version is None else version
    if version not in available:
        raise rundir.RunDirectoryError(
            f"{run} has no agent version {version}; it has {', '.join(map(str, available))}"
        )
    checkpoint = rundir.load_checkpoint(rundir.checkpoint_path(run, version))
    spec = checkpoint["agent"]
    agent = Agent(
        spec["observation_size"], spec["num_actions"], tuple(spec["hidden"]), orthogonal=False
    )
    agent.load_state_dict(checkpoint["weights"])
    return agent.numpy_policy(), checkpoint


def evaluate_run(
    run: Path,
    *,
    version: int | None = None,
    scenario: Any = None,
    vertical_speed: float | None = None,
    episodes: int | None = None,
    greedy: bool = False,
    seed: int = 0,
    steps: int = 5000,
    envs: int = 25,
    balloons: int | None = None,
) -> dict[str, Any]:
    """Test an agent version of a run (default: the last) on the run's final scenario, that
    scenario at another vertical speed, or another scenario. For a multi-balloon run (or with
    ``balloons`` > 1) also fly that many balloons together and score them as a competition."""
    from ballooncomp.scenario import load_scenario
    from ballooncomp.train import rundir

    policy, checkpoint = load_policy(run, version)
    config = rundir.read_yaml(Path(run) / rundir.CONFIG)
    target = load_scenario(config["scenario"] if scenario is None else scenario)
    if vertical_speed is not None:
        target = load_scenario(target, vertical_speed=vertical_speed)
    num_actions = checkpoint["agent"]["num_actions"]
    actor = actor_of(policy, greedy, num_actions)
    result = run_test(actor, target, steps=steps, envs=envs, seed=seed, episodes=episodes)
    report: dict[str, Any] = {
        "version": checkpoint["task"],
        "scenario": target.name,
        "result": result,
    }
    flying = balloons or config.get("balloons", 1)
    if flying > 1:  # a multi-balloon run: score its balloons as a competition too
        report["competition"] = compete(
            policy,
            target,
            flying,
            episodes=episodes or 20,
            greedy=greedy,
            seed=seed,
            num_actions=num_actions,
        )
    return report


@dataclass(frozen=True)
class CompetitionResult:
    """Balloons of one policy flying together: success rate, ranks and points over episodes."""

    balloons: int
    episodes: int
    success_rate: float
    mean_points: float
    median_points: float
    rank_counts: dict[int, int]  # rank → how often (0: no result)
    points: list[int]


def compete(
    policy: NumpyPolicy | None,
    scenario: Scenario,
    balloons: int,
    *,
    episodes: int = 20,
    greedy: bool = False,
    seed: int = 0,
    num_actions: int = 2,
) -> CompetitionResult:
    """Fly ``balloons`` balloons with one policy in one world, ``episodes`` times, and score each
    episode as a competition (see ballooncomp.task.scoring)."""
    from ballooncomp.envs.parallel import BalloonParallelEnv

    env = BalloonParallelEnv(scenario, num_balloons=balloons)
    actor = actor_of(policy, greedy, num_actions)
    rng = np.random.default_rng([seed, 3])
    all_points: list[int] = []
    ranks: dict[int, int] = {}
    successes = 0
    for episode in range(episodes):
        observations, _ = env.reset(seed=seed + episode)
        flights_rewards = np.zeros(balloons)
        while env.agents:
            agents = list(env.agents)
            flat = flatten_observation(
                {k: np.stack([observations[a][k] for a in agents]) for k in observations[agents[0]]}
            )
            actions = actor(flat, rng)
            observations, rewards, _, _, _ = env.step(
                dict(zip(agents, actions.tolist(), strict=True))
            )
            for agent, reward in rewards.items():
                flights_rewards[env.possible_agents.index(agent)] += reward
        scores = env.scores()
        all_points += scores.points.tolist()
        for rank in scores.rank.tolist():
            ranks[rank] = ranks.get(rank, 0) + 1
        successes += int((flights_rewards > 0).sum())
    return CompetitionResult(
        balloons=balloons,
        episodes=episodes,
        success_rate=successes / (balloons * episodes),
        mean_points=float(np.mean(all_points)),
        median_points=float(np.median(all_points)),
        rank_counts=dict(sorted(ranks.items())),
        points=all_points,
    )
