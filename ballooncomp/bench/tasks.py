"""`ballooncomp bench tasks`: every registered task's throughput and its baselines' scores.

For each task, on its reference scenario (``task:<id>``): steps per second of the single env
(``gymnasium.make``) and of the native vector env at N = 1024, each the median of ``repeats``
timed runs of ``seconds`` with actions sampled from the action space up front, and the same
rate as a ratio to JDG's measured in the same run (the machine's speed drifts, ratios less);
then the success rate and the mean result of the random pilot (``episodes`` flights), the hover
pilot and the planner (one flight each: both are deterministic on a deterministic wind).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np

from ballooncomp.core.errors import UserError
from ballooncomp.envs.registration import env_id
from ballooncomp.envs.rollout import Rollout
from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots.by_name import make_pilot
from ballooncomp.scenario import load_scenario
from ballooncomp.scenario.builtin import PAPER_TASK, REFERENCE_PREFIX
from ballooncomp.task import registry

VECTOR_SIZE = 1024
#: every built-in task's rate as a share of JDG's, at least (single and vector env)
TARGET = 0.67
#: where the built-in tasks live
BUILT_IN = "ballooncomp.tasks."


def _rate(step: Callable[[Any], Any], actions: list[Any], seconds: float) -> float:
    count, start = 0, time.perf_counter()
    deadline = start + seconds
    while True:
        for action in actions:
            step(action)
        count += len(actions)
        now = time.perf_counter()
        if now >= deadline:
            return count / (now - start)


def single_rate(task_id: str, seconds: float, seed: int = 0) -> float:
    env = gymnasium.make(env_id(task_id))
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(1000)]
    env.reset(seed=seed)

    def step(action: Any) -> None:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()

    return _rate(step, actions, seconds)


def vector_rate(task_id: str, seconds: float, size: int = VECTOR_SIZE, seed: int = 0) -> float:
    envs = gymnasium.make_vec(
        env_id(task_id), num_envs=size, vectorization_mode="vector_entry_point"
    )
    envs.action_space.seed(seed)
    actions = [envs.action_space.sample() for _ in range(16)]
    envs.reset(seed=seed)
    return _rate(envs.step, actions, seconds) * size


def pilot_score(task_id: str, pilot: str, flights: int = 1, seed: int = 0) -> dict[str, Any]:
    """Success rate, result rate and mean result of one scripted pilot's ``flights`` flights
    on the task's reference scenario (one row of :func:`pilot_scores`); a pilot that cannot fly
    it (the planner, where each episode is drawn) is ``skipped``, with why."""
    started = time.perf_counter()
    scenario = load_scenario(f"{REFERENCE_PREFIX}{task_id}")
    try:
        flier = make_pilot(pilot, scenario)
    except UserError as error:  # the planner, on a scenario that draws each episode
        return {"flights": 0, "skipped": str(error), "seconds": time.perf_counter() - started}
    sim = Simulator(scenario, flights, 1)
    rollout = Rollout(sim, flier, seed=seed, record=False, restart=False)
    flown = rollout.run(flights)
    results = [f.result for f in flown if f.result is not None]
    return {
        "flights": len(flown),
        "success": sum(f.success for f in flown) / len(flown),
        "with_result": len(results) / len(flown),
        "mean_result": float(np.mean(results)) if results else None,
        "seconds": time.perf_counter() - started,
    }


def pilot_scores(task_id: str, episodes: int = 200, seed: int = 0) -> dict[str, dict[str, Any]]:
    """Success rate, result rate and mean result of the random, hover and planner pilots."""
    return {
        name: pilot_score(task_id, name, count, seed)
        for name, count in (("random", episodes), ("hover", 1), ("planner", 1))
    }


def bench_tasks(
    seconds: float = 0.5,
    repeats: int = 3,
    episodes: int = 200,
    task_ids: list[str] | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Throughput and baseline scores of every registered task (or ``task_ids``)."""
    say = progress or (lambda _: None)
    ids = task_ids or registry.task_ids()
    rows = []
    for task_id in ids:
        say(f"{task_id}: single env")
        single, single_jdg, vector, vector_jdg = [], [], [], []
        for _ in range(repeats):  # JDG interleaved: the ratio sees the same machine state
            single.append(single_rate(task_id, seconds))
            single_jdg.append(single_rate(PAPER_TASK, seconds))
        say(f"{task_id}: vector env, N = {VECTOR_SIZE}")
        for _ in range(repeats):
            vector.append(vector_rate(task_id, seconds))
            vector_jdg.append(vector_rate(PAPER_TASK, seconds))
        say(f"{task_id}: pilots")
        task = registry.get_task(task_id)
        rows.append(
            {
                "task": task_id,
                "name": task.name,
                "better": task.better,
                "single": statistics.median(single),
                "single_vs_jdg": statistics.median(
                    s / j for s, j in zip(single, single_jdg, strict=True)
                ),
                "vector": statistics.median(vector),
                "vector_vs_jdg": statistics.median(
                    v / j for v, j in zip(vector, vector_jdg, strict=True)
                ),
                "pilots": pilot_scores(task_id, episodes),
            }
        )
    # The targets hold for the built-in tasks (a plug-in installed beside is measured, not held).
    built_in = [r for r in rows if registry.get_task(r["task"]).__module__.startswith(BUILT_IN)]
    targets = {}
    if built_in:
        targets = {
            f"every built-in task ≥ {TARGET}× JDG, single env": all(
                r["single_vs_jdg"] >= TARGET for r in built_in
            ),
            f"every built-in task ≥ {TARGET}× JDG, vector env N = {VECTOR_SIZE}": all(
                r["vector_vs_jdg"] >= TARGET for r in built_in
            ),
        }
    return {
        "seconds": seconds,
        "repeats": repeats,
        "episodes": episodes,
        "vector_size": VECTOR_SIZE,
        "rows": rows,
        "targets": targets,
    }
