"""Conformance checks for task plug-ins, to call from a plug-in's own tests.

>>> from ballooncomp.testing import check_task
>>> check_task("jdg")  # raises AssertionError naming the broken rule, or returns None

The checks fly random flights in batches and hold the task to the contract in
:mod:`ballooncomp.task`: declared attributes, observation shapes and bounds, per-step
rewards and terminations, results, determinism under a seed, independence of the environments
of a batch, and Gymnasium's own ``check_env`` on the single-balloon environment.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from ballooncomp.envs.rollout import Rollout, View
from ballooncomp.envs.simulator import Simulator
from ballooncomp.scenario import Scenario, load_scenario
from ballooncomp.scenario import builtin as scenarios
from ballooncomp.task import Task, TaskConfig, registry


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise AssertionError(message)


def _scenario_for(task_id: str, params: dict[str, Any] | None, scenario: Any) -> Scenario:
    """The scenario to check a task in: given, or the paper's start in a gentle layered wind.

    The gentle wind lets the hovering balloon (see :func:`_actions`) fly until the time limits.
    Without ``params``, the task's parameters are those of its reference scenario.
    """
    if params is None:
        params = registry.get_task(task_id).reference().get("task", {})
    if scenario is not None:
        data = load_scenario(scenario).to_dict()
        data["task"] = {"id": task_id, **params}
        return load_scenario(data)
    data = scenarios.builtin("paper")
    data["name"] = f"check-{task_id}"
    data["wind"] = {
        "kind": "layers",
        "altitudes": [0.0, 0.5, 1.0],
        "direction_deg": [0, 180, 90],
        "speed": [0.001, 0.002, 0.0015],
    }
    data["task"] = {"id": task_id, **params}
    return load_scenario(data)


class _CheckPilot:
    """Random actions for the whole (E, N) batch, except balloon 0 of env 0, which hovers near
    the ground (up, down, ...) and takes no task action, so that at least one flight reaches
    the scenario's and the task's time limits. ``env``: fly only that env's share (the same
    draws), to fly an environment of the batch alone."""

    def __init__(
        self, shape: tuple[int, int], nvec: tuple[int, ...], env: int | None = None
    ) -> None:
        self.shape, self.nvec, self.env = shape, nvec, env
        self.count = 0

    def act(self, view: View, rng: np.random.Generator) -> np.ndarray:
        vertical = rng.integers(0, self.nvec[0], size=self.shape)
        vertical[0, 0] = self.nvec[0] - 1 if self.count % 2 == 0 else 0
        chosen = vertical[..., None]
        if len(self.nvec) > 1:
            task = rng.integers(0, self.nvec[1], size=self.shape)
            task[0, 0] = 0
            chosen = np.stack([vertical, task], axis=-1)
        self.count += 1
        if self.env is not None:
            chosen = chosen[self.env : self.env + 1]
        return (
            chosen.reshape(-1, chosen.shape[-1]).squeeze(-1)
            if len(self.nvec) == 1
            else chosen.reshape(-1, 2)
        )


def check_task_class(task: type[Task]) -> None:
    """The declared attributes of a Task class."""
    name = task.__name__
    _require(isinstance(task, type) and issubclass(task, Task), f"{name} must subclass Task")
    _require(
        isinstance(task.Config, type) and issubclass(task.Config, TaskConfig),
        f"{name}.Config must subclass ballooncomp.task.TaskConfig",
    )
    _require(task.better in ("smaller", "larger"), f"{name}.better must be 'smaller' or 'larger'")
    _require(
        isinstance(task.task_actions, int) and task.task_actions >= 1,
        f"{name}.task_actions must be an int ≥ 1 (1 = no task action)",
    )
    _require(bool(task.name), f"{name}.name must give the competition name")


def _fly(
    scenario: Scenario,
    num_envs: int,
    num_balloons: int,
    steps: int,
    seed: int,
    env: int | None = None,
) -> list[dict[str, np.ndarray]]:
    """Random flights with restarts, through the rollout every front end's flights go through;
    every step's arrays. ``env``: fly that environment of the ``num_envs`` batch alone."""
    shape = (num_envs, num_balloons)
    sim = Simulator(scenario, 1 if env is not None else num_envs, num_balloons)
    pilot = _CheckPilot(shape, sim.actions.nvec, env)
    rollout = Rollout(
        sim, pilot, seed=seed + (env or 0), rng=np.random.default_rng(seed), record=False
    )
    keys = sim.task.observation_keys()
    record = []
    for _ in range(steps):
        observed = sim.task.observe(sim.world)
        _check_observation(observed, keys, sim.task.shape)
        was_alive = sim.world.alive.copy()
        outcome = rollout.step().outcome
        _check_outcome(outcome, sim.task.shape, was_alive)
        results = sim.results()
        _require(
            results.shape == sim.task.shape and results.dtype.kind == "f",
            f"results() must return float (E, N) = {sim.task.shape}, got {results.dtype} {results.shape}",
        )
        record.append(
            {
                "reward": outcome.reward.copy(),
                "finished": outcome.finished.copy(),
                "results": results.copy(),
                **{f"obs/{k}": np.array(v, dtype=np.float64) for k, v in observed.items()},
            }
        )
    return record


def _check_observation(observed: dict, keys: dict, shape: tuple[int, int]) -> None:
    _require(
        set(observed) == set(keys),
        f"observe() keys {sorted(observed)} differ from observation_keys() {sorted(keys)}",
    )
    for name, key in keys.items():
        value = np.asarray(observed[name])
        expected = (*shape, *key.shape)
        _require(
            value.shape == expected,
            f"observe()[{name!r}] has shape {value.shape}, expected {expected}",
        )
        _require(bool(np.all(np.isfinite(value))), f"observe()[{name!r}] holds NaN or infinity")
        _require(
            bool(np.all((value >= key.low) & (value <= key.high))),
            f"observe()[{name!r}] leaves its declared bounds [{key.low}, {key.high}]",
        )


def _check_outcome(outcome: Any, shape: tuple, was_alive: np.ndarray) -> None:
    _require(
        outcome.reward.shape == shape, f"reward must have shape {shape}, got {outcome.reward.shape}"
    )
    _require(
        outcome.finished.shape == shape and outcome.finished.dtype == bool,
        "TaskStep.finished must be bool (E, N)",
    )
    _require(bool(np.all(np.isfinite(outcome.reward))), "reward holds NaN or infinity")
    _require(
        not bool(np.any(outcome.finished & ~was_alive)),
        "step() finished a balloon that was not flying",
    )
    _require(
        not bool(np.any((outcome.reward != 0) & ~was_alive)),
        "step() rewarded a balloon whose flight had already ended",
    )


def _assert_same(first: list[dict], second: list[dict], what: str, select=lambda a: a) -> None:
    for step, (a, b) in enumerate(zip(first, second, strict=True)):
        for key in a:
            if not np.array_equal(select(a[key]), select(b[key]), equal_nan=True):
                raise AssertionError(f"{what}: {key!r} differs at step {step}")


def check_task(
    task: str | type[Task],
    params: dict[str, Any] | None = None,
    *,
    scenario: Any = None,
    num_envs: int = 3,
    num_balloons: int = 2,
    steps: int | None = None,
    seed: int = 0,
    gymnasium_checks: bool = True,
) -> None:
    """Check a task against the plug-in contract; raises AssertionError on the first breach.

    ``task``: a registered id, or a Task class (registered for the check under its name).
    ``params``: the task's parameters (defaults of its Config otherwise); ``scenario``: a
    scenario whose wind, balloon and limits to fly instead of the default (its task is
    replaced by ``task`` with ``params``). ``steps`` defaults to a little over
    two episodes' length, so that time limits (the task's and the scenario's) are reached.
    """
    if isinstance(task, str):
        task_id, task_class = task, registry.get_task(task)
    else:
        task_id, task_class = f"check-{task.__name__.lower()}", task
        registry.register_task(task_id, task, source="ballooncomp.testing.check_task")
    check_task_class(task_class)
    scenario = _scenario_for(task_id, params, scenario)
    steps = 2 * scenario.max_steps + 10 if steps is None else steps
    batch = _fly(scenario, num_envs, num_balloons, steps, seed)
    _assert_same(batch, _fly(scenario, num_envs, num_balloons, steps, seed), "same seed, other run")
    # Env e of a batch must behave as a batch of one with env e's generator: no leaks.
    for env in range(num_envs):
        alone = _fly(scenario, num_envs, num_balloons, steps, seed, env)
        _assert_same(
            [{k: v[env : env + 1] for k, v in row.items()} for row in batch],
            alone,
            f"environment {env} of a batch differs from the same environment alone",
        )
    if gymnasium_checks:
        _gymnasium_checks(scenario)


def _gymnasium_checks(scenario: Scenario) -> None:
    import gymnasium
    from gymnasium.utils.env_checker import check_env

    from ballooncomp.envs.registration import GENERIC_ID

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gymnasium.make(GENERIC_ID, scenario=scenario)
        check_env(env.unwrapped)
        env.close()
    problems = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    _require(not problems, f"gymnasium's check_env warned: {problems}")
