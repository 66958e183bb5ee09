"""Peers of our trainer in ``bench train``: Stable-Baselines3's PPO on the same curriculum.

A peer trial is one of our trials with SB3's PPO in place of ours: the same final scenario and
curriculum (tasks, threshold, iterations per task), the same step budget per task (our
``max_iterations`` × ``steps_per_iteration`` training steps; SB3 collects ``n_steps`` per
iteration), the same mastery test after every iteration, drawn from the same seeds, and the
same final tests (the paper's 5000 steps, sampling and greedy) of the best model of the last
task. Two settings: SB3's defaults, and the paper's settings as near as SB3 has them (it
clips each network's gradient norm where the paper clips each gradient element).

Needs the ``[peers]`` extra (stable-baselines3).
"""

from __future__ import annotations

import copy
import math
import time
import warnings
from typing import Any

import numpy as np

from ballooncomp.core.errors import UserError
from ballooncomp.envs.registration import GENERIC_ID
from ballooncomp.envs.rollout import View
from ballooncomp.scenario import load_scenario
from ballooncomp.train import curriculum as schedules
from ballooncomp.train.config import TestConfig, TrainConfig
from ballooncomp.train.evaluate import run_test
from ballooncomp.train.runner import derive_seed

#: SB3's PPO keyword arguments per peer; "policy_kwargs" names its activation by string
PEERS: dict[str, dict[str, Any]] = {
    "sb3-default": {},
    "sb3-paper": {
        "n_steps": 1000,
        "batch_size": 32,
        "n_epochs": 10,
        "learning_rate": 2.5e-4,
        "gamma": 0.99,
        "gae_lambda": 0.9,
        "clip_range": 0.1,
        "ent_coef": 0.0,
        "max_grad_norm": 0.5,
        "normalize_advantage": False,
        "policy_kwargs": {
            "net_arch": {"pi": [128, 64, 32], "vf": [128, 64, 32]},
            "activation_fn": "relu",
            "ortho_init": False,
        },
    },
}


def require_sb3() -> Any:
    """Stable-Baselines3's PPO, or a clear error without the [peers] extra."""
    try:
        from stable_baselines3 import PPO
    except ImportError:
        raise UserError(
            "SB3 peers need the [peers] extra: pip install torch==2.13.0 -e '.[peers]'"
        ) from None
    return PPO


def check_peers(names: tuple[str, ...], experiment: str | None = None) -> None:
    """Refuse, before anything runs, a peer that does not exist, a machine without SB3, and an
    experiment the peers cannot run (the adaptive curriculum is ours only)."""
    unknown = [name for name in names if name not in PEERS]
    if unknown:
        raise UserError(f"--peer {unknown[0]!r} is not a peer; use {', '.join(PEERS)}")
    if names and experiment == "adaptive":
        raise UserError("SB3 peers run the fixed curricula; the adaptive one is ours only")
    if names:
        require_sb3()


class SB3Pilot:
    """An SB3 model as a pilot of our rollouts (it sees the flat observation, as it trains)."""

    def __init__(self, model: Any, greedy: bool) -> None:
        self.model, self.greedy = model, greedy

    def act(self, view: View, rng: np.random.Generator) -> np.ndarray:
        actions, _ = self.model.predict(view.flat, deterministic=self.greedy)
        return np.asarray(actions, dtype=np.int64)


def _kwargs(peer: str) -> dict[str, Any]:
    import torch

    kwargs = copy.deepcopy(PEERS[peer])
    policy = kwargs.get("policy_kwargs")
    if policy and "activation_fn" in policy:
        policy["activation_fn"] = {"relu": torch.nn.ReLU, "tanh": torch.nn.Tanh}[
            policy["activation_fn"]
        ]
    return kwargs


def peer_trial(peer: str, config: TrainConfig, max_steps: int | None = None) -> dict[str, Any]:
    """One trial of ``config``'s curriculum trained by SB3's PPO with the ``peer``'s settings:
    the summary's figures (as our trials report them) and the test curve. ``max_steps`` caps
    the whole trial's training steps (the last task reached is then tested as the final one)."""
    import gymnasium
    import torch

    curriculum = config.curriculum
    check_peers((peer,), curriculum.schedule)
    ppo_class = require_sb3()
    torch.set_num_threads(1)  # one core per trial, as ours
    final = load_scenario(config.scenario)
    values = schedules.schedule_values(curriculum)
    ours = config.resolved_ppo()
    budget = curriculum.max_iterations * ours.steps_per_iteration
    if curriculum.max_steps is not None:
        budget = min(budget, curriculum.max_steps)
    test: TestConfig = curriculum.test

    def environment(value: Any) -> tuple[Any, Any]:
        scenario = schedules.task_scenario(final, curriculum.parameter, value)
        flat = load_scenario(scenario, observation="flat")
        return scenario, gymnasium.make(GENERIC_ID, scenario=flat)

    started = time.perf_counter()
    scenario, env = environment(values[0])
    with warnings.catch_warnings():
        # The paper's minibatches (32) do not divide its iteration (1000): SB3 says so; so be it.
        warnings.filterwarnings("ignore", "You have specified a mini-batch size")
        model = ppo_class("MlpPolicy", env, seed=config.seed, device="cpu", **_kwargs(peer))
    iteration_steps = model.n_steps * model.n_envs
    total, curve, tasks = 0, [], 0
    best: dict[str, Any] | None = None
    for number, value in enumerate(values, start=1):
        if max_steps is not None and total >= max_steps:
            break
        if number > 1:
            scenario, env = environment(value)
            model.set_env(env)
        tasks, best, best_success = number, None, -1.0
        for iteration in range(1, math.ceil(budget / iteration_steps) + 1):
            model.learn(iteration_steps, reset_num_timesteps=False)
            total = int(model.num_timesteps)
            result = run_test(
                SB3Pilot(model, test.greedy),
                scenario,
                steps=test.steps,
                envs=test.envs,
                seed=derive_seed(config.seed, "task", number, iteration),
                episodes=test.episodes,
            )
            curve.append({"task": number, "total_steps": total, "success": result.success})
            if result.success > best_success:
                best_success = result.success
                best = copy.deepcopy(model.policy.state_dict())
            if result.success >= curriculum.threshold:
                break
            if max_steps is not None and total >= max_steps:
                break
    if best is not None:
        model.policy.load_state_dict(best)
    goal = schedules.task_scenario(final, curriculum.parameter, values[-1])  # the final task
    protocol = TestConfig()
    finals = [
        run_test(
            SB3Pilot(model, greedy),
            goal,
            steps=protocol.steps,
            envs=protocol.envs,
            seed=derive_seed(config.seed, "final", int(greedy)),
        )
        for greedy in (False, True)
    ]
    judged = finals[1].success if test.greedy else finals[0].success
    return {
        "preset": peer,
        "seed": config.seed,
        "wall_seconds": time.perf_counter() - started,
        "training_steps": total,
        "tasks": tasks,
        "success": finals[0].success,
        "greedy_success": finals[1].success,
        "solved": judged >= curriculum.threshold,
        "curve": curve,
    }


def _peer_job(job: tuple[str, dict[str, Any], int | None]) -> dict[str, Any]:
    peer, config, max_steps = job
    return peer_trial(peer, TrainConfig.model_validate(config), max_steps)


def peer_trials(
    peers: tuple[str, ...],
    configs: list[TrainConfig],
    jobs: int,
    max_steps: int | None = None,
    progress: Any = None,
) -> list[dict[str, Any]]:
    """Every peer on every config, ``jobs`` side by side (fresh processes, one core each)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    say = progress or (lambda _: None)
    work = [
        (peer, config.model_dump(mode="json"), max_steps) for peer in peers for config in configs
    ]
    rows: list[dict[str, Any]] = []
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        futures = [pool.submit(_peer_job, job) for job in work]
        say(f"peer trials: 0 of {len(work)} done")
        for future in as_completed(futures):
            rows.append(future.result())
            say(f"peer trials: {len(rows)} of {len(work)} done")
    order = {
        (peer, config.seed): i
        for i, (peer, config) in enumerate((peer, config) for peer in peers for config in configs)
    }
    return sorted(rows, key=lambda row: order[(row["preset"], row["seed"])])
