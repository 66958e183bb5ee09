"""Planning by search: the cross-entropy method over open-loop action sequences.

For any task, including those with their own action (markers, declarations) and their own
state, where the breadth-first search of :mod:`ballooncomp.pilots.planner` cannot merge states.
A population of action sequences (vertical and task parts, one per step) is flown in one
batched simulator; the best tenth, ranked by success, then by having a result, then by the
result (the task's ``better``), then by a shorter flight, reshape the per-step action
probabilities; the best flight seen is kept. With a deterministic wind an open-loop sequence
is a complete plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots.planner import planning_scenario, planning_simulator
from ballooncomp.scenario import Scenario
from ballooncomp.world import WindField, WindSchedule


@dataclass(frozen=True)
class Plan:
    """A flight found by search: its actions, (T,) or (T, 2), and what it earns."""

    actions: np.ndarray
    success: bool
    result: float  # NaN: no result


def _ranking(
    success: np.ndarray, results: np.ndarray, lengths: np.ndarray, better: str
) -> np.ndarray:
    """Indices best first: success, a result, the result, a shorter flight."""
    valid = np.isfinite(results)
    oriented = np.where(valid, results if better == "smaller" else -results, np.inf)
    return np.lexsort((lengths, oriented, ~valid, ~success))


def _fly(sim: Simulator, vertical: np.ndarray, task: np.ndarray | None) -> tuple:
    """Fly each sequence in its own environment: success, results, flight lengths."""
    count, horizon = vertical.shape
    sim.reset(seed=0)
    length = np.full(count, horizon)
    flying = np.ones(count, dtype=bool)
    for step in range(horizon):
        actions = vertical[:, step, None]
        if task is not None:
            actions = np.stack([actions, task[:, step, None]], axis=-1)
        outcome = sim.step(actions)
        ended = (outcome.terminated | outcome.truncated)[:, 0] & flying
        length[ended] = step + 1
        flying &= ~ended
        if not flying.any():
            break
    return sim.success()[:, 0], sim.results()[:, 0], length


def search_flight(
    scenario: Scenario,
    *,
    population: int = 2048,
    iterations: int = 40,
    elite_fraction: float = 0.1,
    smoothing: float = 0.7,
    seed: int = 0,
    wind: WindField | WindSchedule | None = None,
) -> Plan:
    """The best flight the cross-entropy method finds in ``scenario`` (deterministic wind), or
    in ``wind`` instead of the scenario's.

    Deterministic for a seed. Each iteration flies ``population`` sequences of the scenario's
    whole length, so the cost is ``iterations × population × max_steps`` balloon steps.
    """
    rng = np.random.default_rng(seed)
    sim = planning_simulator(planning_scenario(scenario, wind), population, wind)
    horizon, vertical_count, task_count = scenario.max_steps, sim.actions.vertical, sim.actions.task
    better = sim.task.better
    p_vertical = np.full((horizon, vertical_count), 1.0 / vertical_count)
    p_task = None
    # only the task actions that mean something are tried (a mixture's action is as wide as
    # its widest task's, whatever task it flies); the others keep probability 0
    meaningful = np.arange(task_count) < sim.task.meaningful_task_actions
    if task_count > 1:
        # Task actions end flights (a marker) or happen once (a declaration): rare at first,
        # except before launch, where a declaration is made.
        count = int(meaningful.sum())
        rare = min(0.5, 4.0 / horizon) if count > 1 else 0.0
        p_task = np.zeros((horizon, task_count))
        p_task[:, 0] = 1.0 - rare
        p_task[:, 1:count] = rare / max(count - 1, 1)
        p_task[0, :count] = 1.0 / count
    elites = max(2, int(population * elite_fraction))
    best: tuple | None = None
    for _ in range(iterations):
        vertical = _sample(rng, p_vertical, population)
        task = None if p_task is None else _sample(rng, p_task, population)
        success, results, lengths = _fly(sim, vertical, task)
        order = _ranking(success, results, lengths, better)
        top = order[0]
        candidate = (bool(success[top]), float(results[top]), int(lengths[top]))
        if best is None or _better(candidate, best, better):
            chosen = vertical[top, : lengths[top]]
            if task is not None:
                chosen = np.stack([chosen, task[top, : lengths[top]]], axis=-1)
            best = (*candidate, chosen)
        p_vertical = _update(
            p_vertical, vertical[order[:elites]], lengths[order[:elites]], smoothing
        )
        if p_task is not None and task is not None:
            p_task = _update(p_task, task[order[:elites]], lengths[order[:elites]], smoothing)
            if not meaningful.all():  # (else as it is, to the last bit)
                p_task = np.where(meaningful, p_task, 0.0)
                p_task /= p_task.sum(axis=1, keepdims=True)
    assert best is not None
    return Plan(best[3], best[0], best[1])


def _sample(rng: np.random.Generator, probabilities: np.ndarray, count: int) -> np.ndarray:
    """(count, H) actions, each step's drawn from its row of ``probabilities`` (H, A)."""
    cumulative = probabilities.cumsum(axis=1)
    draws = rng.random((count, len(probabilities), 1))
    return (draws > cumulative[None, :, :-1]).sum(axis=2)


def _update(
    probabilities: np.ndarray, chosen: np.ndarray, lengths: np.ndarray, smoothing: float
) -> np.ndarray:
    """Move each step's probabilities towards the elite's choices at that step, counting only
    elites still flying then (the rest of a sequence did nothing)."""
    horizon, count = probabilities.shape
    flew = np.arange(horizon)[None, :] < lengths[:, None]  # (k, H)
    counts = np.stack([((chosen == a) & flew).sum(axis=0) for a in range(count)], axis=1)
    totals = counts.sum(axis=1, keepdims=True)
    target = np.where(totals > 0, counts / np.maximum(totals, 1), probabilities)
    updated = smoothing * target + (1 - smoothing) * probabilities
    # never quite 0: the search can still change its mind
    updated = np.maximum(updated, 1e-3)
    return updated / updated.sum(axis=1, keepdims=True)


def _better(a: tuple, b: tuple, better: str) -> bool:
    """Whether (success, result, length) ``a`` beats ``b``."""
    order = _ranking(np.array([a[0], b[0]]), np.array([a[1], b[1]]), np.array([a[2], b[2]]), better)
    return bool(order[0] == 0 and a[:3] != b[:3])
