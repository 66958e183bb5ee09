"""The algorithms a benchmark compares, behind one small interface.

An algorithm is an object with a ``description``, a ``seedless`` flag and
``train(source, steps, seed, folder) -> Trained``: it learns the scenario ``source``
(``task:<id>``) within ``steps`` environment steps, from ``seed``, keeping whatever it writes in
``folder``, and returns the pilot that flies the test episodes with the steps it used. A
scripted pilot learns nothing (``seedless``: its flights are the same for every seed, so one
seed is flown). An algorithm that can learn among other balloons (the ``fleet`` condition:
several balloons in each world, one policy flying them all) sets ``fleets`` and takes
``balloons``, the balloons per world, as a keyword of ``train``; one without ``fleets`` is
skipped there. Add one with :func:`register_algorithm`; docs/benchmark.md shows the SB3 peer
as the example.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from ballooncomp.core.errors import UserError
from ballooncomp.envs.rollout import Pilot
from ballooncomp.pilots.by_name import make_pilot
from ballooncomp.pilots.planner import draws_its_wind
from ballooncomp.scenario import Scenario, load_scenario
from ballooncomp.task import registry


class CannotFly(UserError):
    """The algorithm cannot fly this task (the planner on a task that draws its episodes): the
    benchmark's row says so and has no score. Any other error stops the benchmark."""


@dataclass(frozen=True)
class Trained:
    """What an algorithm hands the test: the pilot, and the training steps it used."""

    pilot: Pilot
    training_steps: int


class Algorithm(Protocol):
    """An algorithm of the benchmark (the module's docstring says the contract). Optional: a
    ``fleets`` flag, True where ``train`` also takes ``balloons`` (the balloons per world it
    learns among, under the ``fleet`` condition; they do not observe each other)."""

    description: str
    seedless: bool

    def train(self, source: str, steps: int, seed: int, folder: Path) -> Trained: ...


def can_fly_fleets(learner: Algorithm) -> bool:
    """Whether ``learner`` learns among other balloons: its ``fleets`` flag (absent: it does
    not, as an algorithm written before the flag)."""
    return bool(getattr(learner, "fleets", False))


@dataclass(frozen=True)
class Scripted:
    """A pilot that is not learned (:mod:`ballooncomp.pilots.by_name`); trains nothing."""

    pilot: str
    description: str
    seedless: bool = True
    #: a pilot flies each balloon of a world as it would fly it alone
    fleets: bool = True

    def train(self, source: str, steps: int, seed: int, folder: Path, balloons: int = 1) -> Trained:
        scenario = load_scenario(source)
        try:
            return Trained(make_pilot(self.pilot, scenario), 0)
        except UserError as error:  # e.g. the planner on a drawn episode
            raise CannotFly(str(error)) from None


#: PPO where the wind flown is drawn per episode (examples/train/forecast.yaml's): one day's
#: flight is a noisy sample, so an iteration flies about eighty days, not the fast preset's ten
DRAWN_TRUTHS_PPO = {"num_envs": 32, "steps_per_iteration": 4096, "minibatch_size": 512}
#: its mastery test: thirty flights, each on another day, so that a lucky test ends a task less
#: often
DRAWN_TRUTHS_TEST = {"episodes": 30, "envs": 10}
#: where the wind is drawn, a task is mastered when the agent lands in this share of the flights
#: the oracle lands in: a day's truth may allow no landing, so no fixed rate fits every task
ORACLE_SHARE = 0.75


def drawn_truths_fields(scenario: Scenario, seed: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """The PPO and curriculum fields ours trains with where the wind flown is drawn per
    episode: :data:`DRAWN_TRUTHS_PPO`, the test :data:`DRAWN_TRUTHS_TEST`, the mastery
    threshold :data:`ORACLE_SHARE` of the oracle's success on such a test (its days drawn
    from ``seed``, apart from the benchmark's test days), and the last task trained on until
    the budget (a success rate below the oracle's can still be bettered once mastered). Where
    the oracle cannot fly the scenario (nothing to plan: the mixture draws its task), the
    threshold stays the preset's."""
    from ballooncomp.pilots.episodes import fly_pilot
    from ballooncomp.train.runner import derive_seed

    curriculum: dict[str, Any] = {"test": DRAWN_TRUTHS_TEST, "until": "budget"}
    days = DRAWN_TRUTHS_TEST["episodes"]
    try:
        oracle = fly_pilot(scenario, "oracle", days, seed=derive_seed(seed, "oracle bar"))
    except UserError:
        return dict(DRAWN_TRUTHS_PPO), curriculum
    return dict(DRAWN_TRUTHS_PPO), {**curriculum, "threshold": ORACLE_SHARE * oracle.success}


@dataclass(frozen=True)
class Ours:
    """ballooncomp's trainer: PPO with the ``fast`` preset on the reverse curriculum the task
    declares (:class:`~ballooncomp.task.Learning`: the vertical speed's, or along the
    planner's flight, in the stages it declares), from the reward it declares (and with the
    fresh policy's task-action prior it declares), until the task's last stage is
    mastered or the budget is used (``curriculum.total_steps``) — on the result or rank
    reward until the budget, since a result can still be bettered once every flight succeeds;
    the final agent (the best of the stage it reached: the highest success, then test reward)
    flies greedily. The trial is a run directory in ``folder``, so an interrupted benchmark
    resumes it.

    ``curriculum`` and ``ppo``: fields over those (the fast preset's PPO); ``scenario``:
    fields over the scenario learned (not the one tested), e.g. ``task.reward``. Along the
    planner's flight, a scenario the planner has no flight for (drawn episodes) is learned on
    the vertical speed's curriculum instead. Where the wind flown is drawn per episode (the
    ``forecast`` condition), it learns as :func:`drawn_truths_fields` says: longer iterations,
    larger tests, and a task mastered at three quarters of the oracle's success."""

    description: str = (
        "ballooncomp's PPO (fast preset) on the reverse curriculum the task declares, greedy "
        "final agent"
    )
    seedless: bool = False
    #: trains one policy shared by every balloon of its worlds (``balloons``)
    fleets: bool = True
    #: PPO fields over the fast preset's
    ppo: tuple[tuple[str, Any], ...] = ()
    #: curriculum fields over the default ones
    curriculum: tuple[tuple[str, Any], ...] = ()
    #: scenario fields (dotted) over the scenario learned
    scenario: tuple[tuple[str, Any], ...] = ()

    def train(self, source: str, steps: int, seed: int, folder: Path, balloons: int = 1) -> Trained:
        from ballooncomp.train import rundir
        from ballooncomp.train.acting import AgentPilot
        from ballooncomp.train.config import NoPlannedFlight, along_plan_final, load_train_config
        from ballooncomp.train.runner import Trial
        from ballooncomp.train.schedules import ALONG_PLAN

        scenario = load_scenario(source)
        task = registry.get_task(scenario.task.id)
        learning = task.learning
        declared: dict[str, Any] = {}
        if learning.reward is not None and scenario.task.params.reward is None:
            declared["task.reward"] = learning.reward
        scenario = load_scenario(scenario, **{**declared, **dict(self.scenario)})
        curriculum = dict(self.curriculum)
        declared_ppo = (
            {}
            if learning.task_action_prior is None
            else {"task_action_prior": learning.task_action_prior}
        )
        learned_on = scenario.task.params.reward or task.reward_default
        if learned_on in ("result", "rank") and curriculum.get("schedule") != "adaptive":
            # a result (or a rank, made of results) is bettered after success is reached: the
            # last stage trains on
            curriculum = {"until": "budget", **curriculum}
        if draws_its_wind(scenario) and curriculum.get("schedule") != "adaptive":
            drawn_ppo, drawn_curriculum = drawn_truths_fields(scenario, seed)
            declared_ppo = {**drawn_ppo, **declared_ppo}
            curriculum = {**drawn_curriculum, **curriculum}
        if learning.curriculum == ALONG_PLAN:
            shares = learning.shares()
            declared_values = {} if shares is None else {"values": shares}
            curriculum = {"schedule": ALONG_PLAN, **declared_values, **curriculum}
        if curriculum.get("schedule") == ALONG_PLAN:
            try:
                scenario = along_plan_final(scenario)  # planned here: the config keeps it
            except NoPlannedFlight:  # no flight to start along: the default curriculum
                curriculum = {
                    k: v for k, v in curriculum.items() if k not in ("schedule", "values")
                }
        config = load_train_config(
            {
                "scenario": scenario,
                "preset": "fast",
                "ppo": {**declared_ppo, **dict(self.ppo)},
                "seed": seed,
                "balloons": balloons,
                "curriculum": {**curriculum, "total_steps": steps},
            }
        )
        trial = Trial(config, folder)
        summary = trial.run(resume=(folder / rundir.MARKER).exists())
        return Trained(AgentPilot(trial.final_policy(), greedy=True), summary.training_steps)


@dataclass(frozen=True)
class SB3PPO:
    """Stable-Baselines3's PPO with its defaults on the flat observation (the ``[peers]``
    extra); its deterministic actions fly the test. Nothing is saved: a model file is a pickle,
    which a shared benchmark folder must not hold."""

    description: str = "Stable-Baselines3's PPO, its defaults, flat observation, deterministic"
    seedless: bool = False
    #: a Gymnasium environment flies one balloon: no fleet
    fleets: bool = False

    def train(self, source: str, steps: int, seed: int, folder: Path) -> Trained:
        import gymnasium
        import torch

        from ballooncomp.bench.peers import SB3Pilot, require_sb3
        from ballooncomp.envs.registration import GENERIC_ID

        ppo = require_sb3()
        torch.set_num_threads(1)  # one core per job, as ours
        env = gymnasium.make(GENERIC_ID, scenario=load_scenario(source, observation="flat"))
        model = ppo("MlpPolicy", env, seed=seed, device="cpu", verbose=0)
        model.learn(total_timesteps=steps)
        return Trained(SB3Pilot(model, greedy=True), int(model.num_timesteps))


ALGORITHMS: dict[str, Algorithm] = {
    "random": Scripted("random", "uniformly random actions (the score's 0)", seedless=False),
    "hover": Scripted("hover", "up and down in turn along the ground"),
    "climb-then-descend": Scripted("climb-then-descend", "climbs, then descends"),
    "planner": Scripted("planner", "the planned flight on the known wind (the score's 1)"),
    "mpc": Scripted("mpc", "replans on the briefing corrected by the wind felt"),
    "mpc-every-step": Scripted("mpc-every-step", "the MPC pilot, replanning at every step"),
    "oracle": Scripted("oracle", "plans on the wind each episode really flies"),
    "ours": Ours(),
    "sb3": SB3PPO(),
}


def register_algorithm(name: str, algorithm: Algorithm) -> None:
    """Add an algorithm under ``name`` (``ballooncomp benchmark --algos name``): an object with
    ``description``, ``seedless`` and ``train``, and optionally ``fleets`` (the module's
    docstring)."""
    if not name or not all(c.isalnum() or c in "-_" for c in name):
        raise ValueError(f"an algorithm's name is letters, digits, - and _: not {name!r}")
    ALGORITHMS[name] = algorithm


def algorithm(name: str) -> Algorithm:
    if name not in ALGORITHMS:
        raise UserError(f"--algos: unknown algorithm {name!r}; use {', '.join(ALGORITHMS)}")
    return ALGORITHMS[name]
