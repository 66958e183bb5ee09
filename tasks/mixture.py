"""A task drawn per episode from several: one policy for many competition tasks."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from pydantic import Field, model_validator

from ballooncomp.core.errors import FieldProblem
from ballooncomp.task import Batch, Drawing, ObservationKey, Part, TaskStep, constant
from ballooncomp.task.entries import ShownState
from ballooncomp.tasks.sequence import SequenceConfig, SeveralTasks, _Turn
from ballooncomp.world import World, any_true, restore_arrays


class MixtureConfig(SequenceConfig):
    chosen: int | None = Field(
        None, ge=0, description="fly this task (its index) in every episode instead of drawing"
    )

    @model_validator(mode="after")
    def _chosen_exists(self) -> MixtureConfig:
        if self.chosen is not None and self.chosen >= len(self.tasks):
            raise FieldProblem.at(
                ("chosen",), f"{self.chosen} is not a task index (0–{len(self.tasks) - 1})"
            )
        return self


class TaskMixture(SeveralTasks):
    """Fly one of several tasks, drawn uniformly per episode for each environment (or always
    ``chosen``): a goal-conditioned agent's curriculum of tasks, or a task-conditioned agent.

    The observation holds every task's entries, prefixed ``t1_``, ``t2_``, …, and ``task_id``:
    a one-hot vector of the drawn task. Rewards, the end of the flight and success are the drawn
    task's; each task is scored as its own part (no result where it was not drawn), and the
    result (:meth:`results`) is 1 where the drawn task has one; the ``result`` reward pays the
    drawn task's result reward (its result, by its own rules and scale). A mixture that always
    flies its ``chosen`` task scores as that task: its result, which results are better, its
    scale. Task action: the drawn task's, as wide as the widest task's (a value beyond the drawn
    task's actions means nothing).
    """

    Config = MixtureConfig
    better = "larger"
    name = "Task drawn per episode"
    result_description = "1 when the drawn task has a result (each task is scored on its own)"
    result_unit = "count"

    @classmethod
    def reference(cls) -> dict[str, Any]:
        return {
            "task": {
                "tasks": [
                    {"id": "jdg"},
                    # HWZ's own reference goals, both upwind (hovering reaches neither)
                    {"id": "hwz", "goals": [[0.4, 0.5, 0.0], [0.3, 0.5, 0.0]]},
                    {"id": "xdt", "time_limit": 100},
                ]
            }
        }

    @classmethod
    def components(cls, config: MixtureConfig) -> dict[str, dict[str, Any]]:  # type: ignore[override]
        """Each task of the mixture, chosen in every episode (none where one already is)."""
        if config.chosen is not None:
            return {}
        ids = [str(spec["id"]) for spec in config.tasks]
        unique = len(set(ids)) == len(ids)
        names = ids if unique else [f"{number + 1}-{id_}" for number, id_ in enumerate(ids)]
        return {name: {"chosen": number} for number, name in enumerate(names)}

    @classmethod
    def scenario_problems(cls, config: MixtureConfig, scenario: Any) -> list:  # type: ignore[override]
        found = super().scenario_problems(config, scenario)
        if config.reward == "result" and scenario.rules is not None:
            # rules around the mixture judge its own result (1 where the drawn task has one)
            found.append(
                (
                    ("reward",),
                    "result with rules is not a reward of a task mixture (the rules would judge "
                    "whether the drawn task has a result, not the result): use sparse or rank",
                )
            )
        return found

    def __init__(self, config: MixtureConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        first = 0 if config.chosen is None else config.chosen
        chosen = np.full(self.shape[0], first, dtype=np.int64)
        #: each environment's task: drawn at its reset (state), or the config's (a constant)
        self.chosen = chosen if config.chosen is None else constant(chosen)
        self._task_id = ShownState(self.shape, len(self.tasks), self._task_id_values)
        self._task_id.changed()  # the first draw's (or the chosen task's), not the blank
        self._ons: list[np.ndarray] | None = None  # each task's balloons, until the next draw
        if config.chosen is not None:  # one task flown with the mixture's layout: scored as it
            alone = self.tasks[config.chosen]
            self.better = alone.better
            self.result_unit = alone.result_unit
            self.result_resolution = alone.result_resolution

    def _on(self, number: int) -> np.ndarray:
        if self._ons is None:
            self._ons = [
                np.broadcast_to((self.chosen == n)[:, None], self.shape)
                for n in range(len(self.tasks))
            ]
        return self._ons[number]

    def _task_id_values(self) -> np.ndarray:
        one_hot = np.eye(len(self.tasks), dtype=np.float32)[self.chosen]
        return np.broadcast_to(one_hot[:, None], (*self.shape, len(self.tasks)))

    def _action_for(self, number: int, task_action: np.ndarray | None) -> np.ndarray | None:
        task = self.tasks[number]
        if task.task_actions == 1 or task_action is None:
            return None
        return np.where(self._on(number) & (task_action < task.task_actions), task_action, 0)

    def observation_keys(self) -> dict[str, ObservationKey]:
        keys = self._task_keys()
        keys["task_id"] = ObservationKey((len(self.tasks),), 0.0, 1.0, "the drawn task, one-hot")
        return keys

    def observe(self, world: World) -> dict[str, np.ndarray]:
        values = self._task_values(world)
        values["task_id"] = self._task_id.value
        return values

    def reset(self, world: World, env_ids: Any, rngs: Sequence[np.random.Generator]) -> None:
        if self.config.chosen is None:
            envs = np.arange(self.shape[0])[env_ids].tolist()
            self.chosen[envs] = [rngs[env].integers(len(self.tasks)) for env in envs]
            self._task_id.changed()
            self._ons = None
        for task in self.tasks:
            task.reset(world, env_ids, rngs)

    def episode_config(self, env: int) -> dict[str, Any]:
        # Every task's drawn fields, not only the chosen one's: the observation shows them all.
        tasks = self._tasks_episode_config(env)
        return {"chosen": int(self.chosen[env]), **({} if tasks is None else {"tasks": tasks})}

    def episode_label(self, env: int) -> str:
        return self.tasks[int(self.chosen[env])].name

    def decide(self, world: World, task_action: np.ndarray | None) -> None:
        for number in self._deciding:
            turn = _Turn(world, self._on(number))
            self.tasks[number].decide(turn, self._action_for(number, task_action))

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        reward = np.zeros(self.shape)
        finished = np.zeros(self.shape, dtype=bool)
        for number, task in enumerate(self.tasks):
            on = self._on(number)
            if not any_true(on):
                continue
            verdict = task.step(_Turn(world, on), left & on, self._action_for(number, task_action))
            reward += np.where(on, verdict.reward, 0.0)
            finished |= verdict.finished & on
        return TaskStep(reward, finished)

    def _drawn(self, per_task: Sequence[np.ndarray | None], fill: Any) -> np.ndarray:
        """Each balloon's value of its drawn task (``per_task[n]`` may be None where no balloon
        flies task n)."""
        kinds = [np.asarray(values).dtype for values in per_task if values is not None]
        out = np.full(self.shape, fill, dtype=kinds[0] if kinds else np.asarray(fill).dtype)
        for number, values in enumerate(per_task):
            if values is not None:
                on = self._on(number)
                out[on] = np.asarray(values)[on]
        return out

    def parts(self, world: World) -> list[Part]:
        return [
            Part(
                f"{number + 1}. {task.name}",
                task.better,
                np.where(self._on(number), task.results(world), np.nan),
                task.result_unit,
                task.result_resolution,
            )
            for number, task in enumerate(self.tasks)
        ]

    @property
    def meaningful_task_actions(self) -> int:
        chosen = self.config.chosen
        return self.task_actions if chosen is None else self.tasks[chosen].task_actions

    @property
    def scale(self) -> float:
        chosen = self.config.chosen
        return super().scale if chosen is None else self.tasks[chosen].scale

    def result_reward(self, world: World) -> np.ndarray:
        return self._drawn(
            [
                task.result_reward(world) if any_true(self._on(n)) else None
                for n, task in enumerate(self.tasks)
            ],
            0.0,
        )

    def results(self, world: World) -> np.ndarray:
        drawn = self._drawn(
            [
                task.results(world) if any_true(self._on(n)) else None
                for n, task in enumerate(self.tasks)
            ],
            np.nan,
        )
        if self.config.chosen is not None:  # one task flown: its own result
            return drawn
        return np.where(np.isfinite(drawn), 1.0, np.nan)

    def penalties(self, world: World) -> np.ndarray:
        return self._drawn([task.penalties(world) for task in self.tasks], 0.0)

    def competition_penalties(self, world: World) -> np.ndarray:
        return self._drawn([task.competition_penalties(world) for task in self.tasks], 0.0)

    def success(self, world: World, episode_reward: np.ndarray) -> np.ndarray:
        return self._drawn([t.success(world, episode_reward) for t in self.tasks], False)

    def flight_record(self, env: int, balloon: int) -> dict[str, Any]:
        number = int(self.chosen[env])
        return {"task": self.ids[number], **self.tasks[number].flight_record(env, balloon)}

    def drawing(self) -> Drawing:
        return self.tasks[int(self.chosen[0])].drawing()  # the first environment's task

    def state(self) -> dict[str, Any]:
        """The drawn tasks and the tasks' states; nothing for a fixed task of stateless ones
        (so that the planner searches its flights by position, as the task's own)."""
        tasks = {str(number): task.state() for number, task in enumerate(self.tasks)}
        state: dict[str, Any] = {"tasks": tasks} if any(tasks.values()) else {}
        if self.config.chosen is None:
            state["chosen"] = self.chosen.copy()
        return state

    def restore(self, state: Mapping[str, Any]) -> None:
        if self.config.chosen is None:
            restore_arrays(self, state, ("chosen",))
            self._task_id.changed()
            self._ons = None
        self._restore_tasks(state.get("tasks", {str(n): {} for n in range(len(self.tasks))}))
