"""A multi-task flight: several tasks flown in turn, as championships set them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from pydantic import Field, PrivateAttr, ValidationError, model_validator

from ballooncomp.core.errors import FieldProblem, problems
from ballooncomp.task import (
    Batch,
    Drawing,
    ObservationKey,
    Part,
    Task,
    TaskConfig,
    TaskStep,
    registry,
)
from ballooncomp.task.entries import ShownState
from ballooncomp.task.rules import with_rules
from ballooncomp.world import World, any_true, put_rows, restore_arrays


class SequenceConfig(TaskConfig):
    tasks: list[dict[str, Any]] = Field(
        min_length=1,
        # room for every task of the catalogue in one mixture (20 built-ins mix, and plug-ins),
        # and a bound
        max_length=32,
        description="the tasks in flight order, each {id: ..., its parameters}",
    )
    _parsed: list[tuple[str, type[Task], TaskConfig]] = PrivateAttr(default_factory=list)

    @model_validator(mode="after")
    def _each_task(self) -> SequenceConfig:
        found, parsed = [], []
        for number, spec in enumerate(self.tasks):
            data = dict(spec)
            task_id = data.pop("id", None)
            if not isinstance(task_id, str):
                found.append(((number, "id"), "is required: name a registered task"))
                continue
            if task_id in ("sequence", "mixture"):
                found.append(
                    ((number, "id"), f"a {task_id} task cannot be one of several tasks here")
                )
                continue
            try:
                task_class = registry.get_task(task_id)
                parsed.append((task_id, task_class, task_class.Config.model_validate(data)))
            except (registry.UnknownTaskError, registry.TaskLoadError) as error:
                found.append(((number, "id"), str(error)))
            except ValidationError as error:
                for path, message in problems(error, task_class.Config):
                    found.append(((number, *path), message))
        if found:
            raise FieldProblem([(("tasks", *path), message) for path, message in found])
        self._parsed = parsed
        return self

    def parsed(self) -> list[tuple[str, type[Task], TaskConfig]]:
        """Each task's id, class and validated parameters."""
        return list(self._parsed)


class _Turn:
    """The world as one task of the flight sees it: only the balloons flying that task now
    fly (``alive``); everything else is the world's."""

    def __init__(self, world: World, on: np.ndarray) -> None:
        self._world, self.alive = world, world.alive & on

    def __getattr__(self, name: str) -> Any:
        return getattr(self._world, name)


class SeveralTasks(Task):
    """What a task made of several tasks shares (the multi-task flight, the task mixture):
    the tasks built from the config, their scenario checks, and their observation entries
    prefixed ``t1_``, ``t2_``, …"""

    Config = SequenceConfig

    @classmethod
    def scenario_problems(cls, config: SequenceConfig, scenario: Any) -> list:
        found = []
        for number, (_, task_class, params) in enumerate(config.parsed()):
            for path, message in task_class.scenario_problems(params, scenario):
                found.append((("tasks", number, *path), message))
        return found

    def __init__(self, config: SequenceConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        parsed = config.parsed()
        self.ids = [task_id for task_id, _, _ in parsed]
        # each task with its graded distance limits (rule 13.3), as a flight of one would have
        self.tasks = [
            with_rules(task_class(params, batch), None) for _, task_class, params in parsed
        ]
        self.task_actions = max(task.task_actions for task in self.tasks)
        #: the tasks (by number) that take decisions before the move (most do not)
        self._deciding = [
            n for n, task in enumerate(self.tasks) if type(task).decide is not Task.decide
        ]

    def _task_keys(self) -> dict[str, ObservationKey]:
        return {
            f"t{number + 1}_{name}": key
            for number, task in enumerate(self.tasks)
            for name, key in task.observation_keys().items()
        }

    def _task_values(self, world: World) -> dict[str, np.ndarray]:
        return {
            f"t{number + 1}_{name}": value
            for number, task in enumerate(self.tasks)
            for name, value in task.observe(world).items()
        }

    def _tasks_episode_config(self, env: int) -> list[dict[str, Any]] | None:
        """The tasks' specs with each one's drawn fields fixed; None when none draws."""
        fixed = [task.episode_config(env) for task in self.tasks]
        if not any(fixed):
            return None
        return [{**spec, **own} for spec, own in zip(self.config.tasks, fixed, strict=True)]

    def _restore_tasks(self, tasks: Any) -> None:
        if not isinstance(tasks, Mapping) or len(tasks) != len(self.tasks):
            raise ValueError(f"the {self.name.lower()}'s state lacks its tasks' states")
        for number, task in enumerate(self.tasks):
            task.restore(tasks[str(number)])


class MultiTaskFlight(SeveralTasks):
    """Fly several tasks in turn: each task's marks are made in order, and the next task starts
    for a balloon when the previous one has finished its flight for it (its marker dropped,
    its goal reached, its time up). The flight ends with the last task.

    Each task is scored on its own (:meth:`parts`): its result is frozen when it finishes, and a
    task never reached has no result. The observation holds every task's entries, prefixed
    ``t1_``, ``t2_``, … and ``task_index`` (the current task / the number of tasks, 1 when all
    are done). Task action: the current task's, as wide as the widest task's (a value beyond
    the current task's actions means nothing). The sparse reward is the sum of
    the tasks'; the result (:meth:`results`) is the number of tasks done with a result
    (larger): a landing ends the flight, and the task it ends is scored on its landing but not
    counted done.

    A task that measures time or distance from the launch (RTA, XDT) still measures from the
    launch: put it first, or give it the limits that fit.
    """

    Config = SequenceConfig
    better = "larger"
    name = "Multi-task flight"
    result_description = "number of tasks done with a result (each task is scored on its own)"
    result_unit = "count"

    @classmethod
    def reference(cls) -> dict[str, Any]:
        return {
            "task": {
                "tasks": [
                    {"id": "hwz", "goals": [[0.6, 0.5, 0.0], [0.3, 0.5, 0.0]]},
                    {
                        "id": "gbm",
                        "goal": [0.8, 0.5, 0.0],
                        "area": {"kind": "cylinder", "center": [0.74, 0.5], "radius": 0.05},
                    },
                    {"id": "xdt", "time_limit": 200},
                ]
            }
        }

    def __init__(self, config: SequenceConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        #: each balloon's current task; len(tasks) once all are done
        self.current = np.zeros(self.shape, dtype=np.int64)
        #: each task's result, frozen when it finished (NaN before)
        self.frozen = np.full((len(self.tasks), *self.shape), np.nan)
        self._task_index = ShownState(self.shape, 1, self._task_index_values)

    def _action_for(self, number: int, task_action: np.ndarray | None) -> np.ndarray | None:
        task = self.tasks[number]
        if task.task_actions == 1 or task_action is None:
            return None
        mine = (self.current == number) & (task_action < task.task_actions)
        return np.where(mine, task_action, 0)

    def observation_keys(self) -> dict[str, ObservationKey]:
        keys = self._task_keys()
        keys["task_index"] = ObservationKey((1,), 0.0, 1.0, "current task / number of tasks")
        return keys

    def observe(self, world: World) -> dict[str, np.ndarray]:
        values = self._task_values(world)
        values["task_index"] = self._task_index.value
        return values

    def _task_index_values(self) -> np.ndarray:
        return (self.current / len(self.tasks))[..., None]

    def reset(self, world: World, env_ids: Any, rngs: Sequence[np.random.Generator]) -> None:
        for task in self.tasks:
            task.reset(world, env_ids, rngs)
        put_rows(self.current, env_ids, 0)
        put_rows(self.frozen, env_ids, np.nan)
        self._task_index.changed(env_ids)

    def decide(self, world: World, task_action: np.ndarray | None) -> None:
        for number in self._deciding:
            turn = _Turn(world, self.current == number)
            self.tasks[number].decide(turn, self._action_for(number, task_action))

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        reward = np.zeros(self.shape)
        done_now = np.zeros(self.shape, dtype=bool)
        for number, task in enumerate(self.tasks):
            on = self.current == number
            if not any_true(on):
                continue
            verdict = task.step(_Turn(world, on), left & on, self._action_for(number, task_action))
            reward += np.where(on, verdict.reward, 0.0)
            finished = verdict.finished & on
            if any_true(finished):
                self.frozen[number][finished] = task.results(world)[finished]
                done_now |= finished
        if any_true(done_now):
            self.current += done_now
            self._task_index.changed()
        flight_over = done_now & (self.current == len(self.tasks))
        return TaskStep(reward, flight_over)

    def parts(self, world: World) -> list[Part]:
        parts = []
        for number, task in enumerate(self.tasks):
            live = np.where(self.current == number, task.results(world), np.nan)
            results = np.where(self.current > number, self.frozen[number], live)
            name = f"{number + 1}. {task.name}"
            parts.append(Part(name, task.better, results, task.result_unit, task.result_resolution))
        return parts

    def results(self, world: World) -> np.ndarray:
        # The tasks done with a result: the task a landing ended is scored (parts), but not done.
        done = [
            np.isfinite(part.results) & ((self.current > number) | world.alive)
            for number, part in enumerate(self.parts(world))
        ]
        return np.sum(done, axis=0).astype(np.float64)

    def penalties(self, world: World) -> np.ndarray:
        return np.sum([task.penalties(world) for task in self.tasks], axis=0)

    def competition_penalties(self, world: World) -> np.ndarray:
        return np.sum([task.competition_penalties(world) for task in self.tasks], axis=0)

    def success(self, world: World, episode_reward: np.ndarray) -> np.ndarray:
        valid = np.all([np.isfinite(part.results) for part in self.parts(world)], axis=0)
        return (self.current == len(self.tasks)) & valid

    def episode_config(self, env: int) -> dict[str, Any]:
        tasks = self._tasks_episode_config(env)
        return {} if tasks is None else {"tasks": tasks}

    def flight_record(self, env: int, balloon: int) -> dict[str, Any]:
        return {
            "tasks": [
                {"id": task_id, **task.flight_record(env, balloon)}
                for task_id, task in zip(self.ids, self.tasks, strict=True)
            ]
        }

    def drawing(self) -> Drawing:
        drawings = [task.drawing() for task in self.tasks]
        goals = np.concatenate([d.goals for d in drawings])
        radii = None
        if any(d.radii is not None for d in drawings):
            radii = np.concatenate(
                [d.radii if d.radii is not None else np.zeros(len(d.goals)) for d in drawings]
            )
        return Drawing(goals, radii, tuple(area for d in drawings for area in d.areas))

    def state(self) -> dict[str, Any]:
        return {
            "current": self.current.copy(),
            "frozen": self.frozen.copy(),
            "tasks": {str(number): task.state() for number, task in enumerate(self.tasks)},
        }

    def restore(self, state: Mapping[str, Any]) -> None:
        restore_arrays(self, state, ("current", "frozen"))
        self._restore_tasks(state.get("tasks"))
        self._task_index.changed()
