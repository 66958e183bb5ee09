"""Testing agents: the paper's test, vectorised, the agent-version × task matrix, competitions.

The paper tests for 5000 steps in one fresh environment with the stochastic policy and reports
the mean reward of the episodes completed in those steps (a success rate for JDG). Here the same
5000 steps are spread over ``envs`` fresh environments side by side (25 by default). Their episodes
are read in an order that does not depend on episode length, so the statistic is the one
environment's statistic, without favouring short episodes. Success is the task's own
(``info["is_success"]``), whatever its reward.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ballooncomp.core.errors import ConfigError, UserError
from ballooncomp.core.files import confined
from ballooncomp.envs.rollout import ALONE, Fleet, Flight, Pilot, Rollout
from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots.scripted import RandomPilot
from ballooncomp.scenario import Scenario
from ballooncomp.train.acting import AgentPilot, Policy
from ballooncomp.train.networks import load_agent


@dataclass(frozen=True)
class TestResult:
    """A test: success rate and mean episode reward over the episodes counted, with lengths."""

    __test__ = False  # not a pytest test class, despite the name

    success: float  # the share of counted episodes that succeeded (the task's success)
    reward: float  # their mean reward (the paper's "test reward"; the success rate for JDG)
    episodes: int
    successes: int
    mean_length: float
    min_length: int
    max_length: int
    #: the median competition result of the episodes that have one (None: none has)
    median_result: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def of(cls, flights: Sequence[Flight]) -> TestResult:
        if not flights:
            return cls(0.0, 0.0, 0, 0, 0.0, 0, 0)
        lengths = np.array([flight.steps for flight in flights])
        successes = sum(flight.success for flight in flights)
        results = [flight.result for flight in flights if flight.result is not None]
        return cls(
            success=successes / len(flights),
            reward=float(np.mean([flight.reward for flight in flights])),
            episodes=len(flights),
            successes=successes,
            mean_length=float(lengths.mean()),
            min_length=int(lengths.min()),
            max_length=int(lengths.max()),
            median_result=float(np.median(results)) if results else None,
        )


def agent_fleet(checkpoint: dict[str, Any]) -> Fleet:
    """The fleet an agent version flies in: alone, or with the other balloons it observes
    (an agent trained with ``observe_others`` observes those of its training worlds)."""
    others = int(checkpoint.get("others", 0))
    return Fleet(others + 1, True) if others else ALONE


def check_fleet(checkpoint: dict[str, Any], balloons: int = 1) -> None:
    """An agent that observes ``k`` other balloons flies only in worlds of ``k + 1``."""
    fleet = agent_fleet(checkpoint)
    if fleet.others and balloons != fleet.balloons:
        others = fleet.balloons - 1
        raise UserError(
            f"agent version {checkpoint['task']} observes {others} other "
            f"balloon{'s' if others > 1 else ''} "
            f"(trained with observe_others), so it flies in worlds of {fleet.balloons} "
            f"balloons, not {balloons}; fly it with `ballooncomp eval RUN` (or --as-pilots), "
            "which gives it such worlds"
        )


def pilot_of(policy: Policy | None, greedy: bool, scenario: Scenario) -> Pilot:
    """A test pilot: the policy (sampled or greedy), or uniform random for ``None`` (version 0)."""
    return RandomPilot.of(scenario) if policy is None else AgentPilot(policy, greedy)


class Simulators:
    """Test simulators kept for the tests that follow (a trial tests the same task after every
    iteration): a test resets its simulator with its own seed, so a kept one flies as a new one
    would. The ``most`` last used are kept, and those asked for with ``keep`` for good."""

    def __init__(self, most: int = 3) -> None:
        self.most = most
        # (id of the scenario, environments, fleet) → (the scenario, held so that its id stays its
        # own, and its simulator)
        self._recent: dict[tuple[int, int, Fleet], tuple[Scenario, Simulator]] = {}
        self._kept: dict[tuple[int, int, Fleet], tuple[Scenario, Simulator]] = {}

    def __call__(
        self, scenario: Scenario, envs: int, keep: bool = False, fleet: Fleet = ALONE
    ) -> Simulator:
        """A simulator of ``envs`` environments of ``scenario``, each flying ``fleet``."""
        key = (id(scenario), envs, fleet)
        if key in self._kept:
            return self._kept[key][1]
        entry = self._recent.pop(key, None) or (scenario, fleet.simulator(scenario, envs))
        if keep:
            self._kept[key] = entry
            return entry[1]
        self._recent[key] = entry  # the most recent last
        while len(self._recent) > self.most:
            del self._recent[next(iter(self._recent))]
        return entry[1]


def side_by_side(envs: int, steps: int, episodes: int | None) -> int:
    """The environments a test flies side by side: ``envs``, but no more than its steps or
    episodes need."""
    return min(envs, steps) if episodes is None else min(envs, episodes)


def run_test(
    pilot: Pilot,
    scenario: Scenario,
    *,
    steps: int = 5000,
    envs: int = 25,
    seed: int = 0,
    episodes: int | None = None,
    simulators: Simulators | None = None,
    fleet: Fleet = ALONE,
) -> TestResult:
    """Test ``pilot`` on ``scenario``: ``steps`` steps in all, or until ``episodes`` episodes end
    (:func:`test_flights`'s flights, summed up)."""
    flights = test_flights(
        pilot,
        scenario,
        steps=steps,
        envs=envs,
        seed=seed,
        episodes=episodes,
        simulators=simulators,
        fleet=fleet,
    )
    return TestResult.of(flights)


def test_flights(
    pilot: Pilot,
    scenario: Scenario,
    *,
    steps: int = 5000,
    envs: int = 25,
    seed: int = 0,
    episodes: int | None = None,
    simulators: Simulators | None = None,
    fleet: Fleet = ALONE,
) -> list[Flight]:
    """The flights of a test of ``pilot`` on ``scenario``: ``steps`` steps in all, or until
    ``episodes`` episodes end.

    Each balloon of the ``envs`` side-by-side environments (one each, or ``fleet.balloons``)
    is a slot; episodes are put in round-robin order over the slots (episode ``j`` of slot
    ``i`` at position ``j * slots + i``), an order that does not depend on how long they are,
    and read like one environment's run: the episodes that end within ``steps`` steps count.
    With ``episodes``, the first that many count, however many steps that takes.
    ``simulators``: where to take the simulator from (default: a new one).
    """
    balloons = fleet.balloons
    envs = side_by_side(envs, steps, None if episodes is None else -(-episodes // balloons))
    rollout = Rollout(
        (simulators or Simulators(0))(scenario, envs, fleet=fleet),
        pilot,
        seed=seed,
        rng=np.random.default_rng([seed, 1]),
        record=False,
    )
    slots = envs * balloons
    ended: list[list[Flight]] = [[] for _ in range(slots)]
    counted: list[Flight] = []
    steps_used = 0  # steps of the counted episodes, in round-robin order
    while True:
        for flight in rollout.step().flights:
            ended[flight.env * balloons + flight.balloon].append(flight)
        # advance through the round-robin order as far as episodes have ended
        while True:
            slot, index = len(counted) % slots, len(counted) // slots
            if episodes is not None and len(counted) == episodes:
                return counted
            if index >= len(ended[slot]):
                break
            flight = ended[slot][index]
            if episodes is None and steps_used + flight.steps > steps:
                return counted
            counted.append(flight)
            steps_used += flight.steps
        # the next episode in order is still running: stop once it can no longer end in time
        # (a slot whose world waits for its other balloons has not started its next one)
        running = rollout.length.flat[slot] if rollout.flying.flat[slot] else 0
        if episodes is None and steps_used + running > steps:
            return counted


test_flights.__test__ = False  # not a pytest test, despite the name


def version_task_matrix(
    policies: dict[int, Policy | None],
    tasks: dict[int, Scenario],
    *,
    steps: int = 5000,
    envs: int = 25,
    seed: int = 0,
    greedy: bool = False,
) -> np.ndarray:
    """Test success rate of each agent version (rows, 0 = random) on each task (columns).

    The paper's Figure 5: ``policies`` maps version → policy (``None``: the random agent),
    ``tasks`` maps task number → scenario. Rows and columns follow the keys' sorted order.
    """
    versions: Sequence[int] = sorted(policies)
    numbers: Sequence[int] = sorted(tasks)
    matrix = np.zeros((len(versions), len(numbers)))
    for row, version in enumerate(versions):
        for column, number in enumerate(numbers):
            pilot = pilot_of(policies[version], greedy, tasks[number])
            matrix[row, column] = run_test(
                pilot, tasks[number], steps=steps, envs=envs, seed=seed + number
            ).success
    return matrix


def load_policy(run: Path, version: int | None = None) -> tuple[Policy, dict[str, Any]]:
    """Agent version ``version`` of a run (the last when None) as a policy, and its checkpoint."""
    from ballooncomp.train import rundir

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
    path = rundir.checkpoint_path(run, version)
    try:  # a run is shared: a link out of it (checkpoints/ or the file) is refused unread
        confined(run, path, "the run")
    except ConfigError as error:
        raise rundir.RunDirectoryError(error.problems[0]) from None
    checkpoint = rundir.load_checkpoint(path)
    return load_agent(checkpoint, path).policy(), checkpoint


def checkpoint_scenario(
    run: Path, version: int, checkpoint: dict[str, Any], balloons: int = 1
) -> Scenario:
    """The task agent version ``version`` was trained on, as its checkpoint holds it: its wind
    files are read inside the run only (the run carries them, in winds/). ``balloons``: how
    many the caller flies together (:func:`check_fleet`)."""
    from ballooncomp.scenario import load_shared_scenario
    from ballooncomp.train import rundir

    check_fleet(checkpoint, balloons)
    where = rundir.checkpoint_path(run, version)
    data = checkpoint["scenario"]
    if not isinstance(data, dict):
        raise rundir.RunDirectoryError(f"{where}: its scenario is not a mapping (it is damaged)")
    scenario = load_shared_scenario(data, run, f"{where}, its scenario")
    problem = misfit(scenario, checkpoint)
    if problem:  # its own scenario: the checkpoint is damaged
        raise rundir.RunDirectoryError(f"{where}: {problem}, its own (the checkpoint is damaged)")
    return scenario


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
    scenario at another vertical speed, or another scenario: stochastically and greedily, or
    only greedily with ``greedy``. For a multi-balloon run (or with ``balloons`` > 1) also fly
    that many balloons together and score them as a competition."""
    from ballooncomp.scenario import load_scenario
    from ballooncomp.train.config import judged_scenario, run_config

    policy, checkpoint = load_policy(run, version)
    config = run_config(run)
    # the run's scenario as its training tested it (a rank reward judged by the result)
    target = judged_scenario(config.scenario) if scenario is None else load_scenario(scenario)
    if vertical_speed is not None:
        if target.balloon.kind == "thermal":
            raise UserError(
                f"--vertical-speed {vertical_speed} changes nothing: {target.name} flies a "
                "thermal balloon, whose speed follows its envelope; give a --scenario instead"
            )
        if target.balloon.vertical_speed_range is not None:
            raise UserError(
                f"--vertical-speed {vertical_speed} changes nothing: {target.name} draws its "
                "vertical speed (balloon.vertical_speed_range); test with --held-out, or give "
                "a --scenario with a fixed speed"
            )
        target = load_scenario(target, vertical_speed=vertical_speed)
    fleet = agent_fleet(checkpoint)
    flying = balloons or (fleet.balloons if fleet.others else config.balloons)
    check_fits(target, checkpoint, fleet.balloons)
    check_fleet(checkpoint, flying)
    test = {"steps": steps, "envs": envs, "seed": seed, "episodes": episodes, "fleet": fleet}
    report: dict[str, Any] = {
        "version": checkpoint["task"],
        "scenario": target.name,
        "target": target,
        "greedy": run_test(AgentPilot(policy, True), target, **test),
    }
    if not greedy:
        report["stochastic"] = run_test(AgentPilot(policy, False), target, **test)
    if flying > 1:  # a multi-balloon run: score its balloons as a competition too
        report["competition"] = compete(
            AgentPilot(policy, greedy),
            target,
            flying,
            episodes=episodes or 20,
            seed=seed,
            others=fleet.others,
        )
    return report


def check_fits(scenario: Scenario, checkpoint: dict[str, Any], balloons: int = 1) -> None:
    """The agent's observation and actions must be the scenario's, and it must fly in a world
    of ``balloons`` (:func:`check_fleet`), else a clear error."""
    check_fleet(checkpoint, balloons)
    problem = misfit(scenario, checkpoint)
    if problem:
        raise UserError(f"{problem}; test it on a scenario like its own")


def misfit(scenario: Scenario, checkpoint: dict[str, Any]) -> str | None:
    """How a checkpoint's agent does not fit ``scenario`` (its observation, its actions) in
    its own world (:func:`agent_fleet`), or None when it fits."""
    fleet = agent_fleet(checkpoint)
    sim = fleet.simulator(scenario, 1)
    size, spec = sim.observation_size, checkpoint["agent"]
    if spec["observation_size"] == size and tuple(spec["action_nvec"]) == sim.actions.nvec:
        return None
    return (
        f"agent version {checkpoint['task']} observes {spec['observation_size']} floats and "
        f"acts in {spec['action_nvec']}, but scenario {scenario.name!r} gives {size} floats "
        f"and actions {list(sim.actions.nvec)}"
    )


@dataclass(frozen=True)
class CompetitionResult:
    """Balloons of one pilot flying together: success rate, ranks and points over episodes."""

    balloons: int
    episodes: int
    success_rate: float
    mean_points: float
    median_points: float
    rank_counts: dict[int, int]  # rank → how often (0: no result)
    points: list[int]


def compete(
    pilot: Pilot,
    scenario: Scenario,
    balloons: int,
    *,
    episodes: int = 20,
    seed: int = 0,
    others: bool = False,
) -> CompetitionResult:
    """Fly ``balloons`` balloons with one pilot in one world, ``episodes`` times (side by side),
    and score each episode as a competition (see :mod:`ballooncomp.task.scoring`); ``others``:
    each balloon observes the others."""
    sim = Simulator(scenario, episodes, balloons, others=others)
    rollout = Rollout(
        sim, pilot, seed=seed, rng=np.random.default_rng([seed, 3]), restart=False, record=False
    )
    flights = rollout.run(episodes * balloons)
    all_points: list[int] = []
    ranks: dict[int, int] = {}
    for episode in range(episodes):
        scores = sim.standings(episode)
        all_points += scores.points.astype(int).tolist()
        for rank in scores.rank.tolist():
            ranks[rank] = ranks.get(rank, 0) + 1
    return CompetitionResult(
        balloons=balloons,
        episodes=episodes,
        success_rate=sum(flight.success for flight in flights) / (balloons * episodes),
        mean_points=float(np.mean(all_points)),
        median_points=float(np.median(all_points)),
        rank_counts=dict(sorted(ranks.items())),
        points=all_points,
    )
