"""Marks: what a pilot leaves for the judges — dropped markers, logged track points.

:class:`Marks` keeps up to K marks per balloon for a batch, axis-first like the world's
coordinates: ``positions`` (K, 3, E, N), NaN until made, and the step each was made at. A task
records the next mark of the balloons that mark in a step with one call, and reads marks back
as (3, E, N) arrays that :func:`~ballooncomp.task.geometry.distance` takes (NaN where not made:
no result, by plain arithmetic). It saves and restores itself with the task (resume state).

:func:`marker_step` is the whole step of a task flown by dropping markers: drop, end the
flight with the last marker, pay for a good result.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ballooncomp.task.contract import RESULT_ONLY, TaskStep, constant
from ballooncomp.task.entries import ShownState, every_env
from ballooncomp.world import (
    World,
    any_true,
    balloons_where,
    copy_into,
    put_rows,
    restore_arrays,
)

#: the values of a task action, as the catalogue's tasks use them: 0 does nothing, 1 drops
#: the next marker, 2 + k chooses candidate k of a declaration (a goal, a launch point)
NOTHING, DROP, FIRST_CHOICE = 0, 1, 2
#: numbers per mark in an observation: x, y, z and 1 once made
MARK_SIZE = 4


def dropping(world: World, left: np.ndarray, task_action: np.ndarray | None) -> np.ndarray:
    """Balloons that drop a marker this step: the task action is :data:`DROP` and the balloon
    flew at the step's start (alive, or it left the cube during the step: it dropped first)."""
    if task_action is None:
        return np.zeros(left.shape, dtype=bool)
    return (task_action == DROP) & (world.alive | left)


def shown_points(points: np.ndarray) -> np.ndarray:
    """Coordinates as an observation shows them: NaN (not made) as 0, and within the cube (a
    position may lie a tolerance's round-off outside it)."""
    return np.fmax(points, 0.0).clip(0.0, 1.0)


class Marks:
    """Up to ``count`` marks per balloon of an (E, N) batch."""

    def __init__(self, count: int, shape: tuple[int, int]) -> None:
        self.count = count
        self.positions = np.full((count, 3, *shape), np.nan)
        self.steps = np.full((count, *shape), -1, dtype=np.int64)
        self.made = np.zeros(shape, dtype=np.int64)
        self._shown = ShownState(shape, count * MARK_SIZE, self._observation)
        self._nobody = constant(np.zeros(shape, dtype=bool))
        self._clean = True  # no mark made since every environment was reset

    def reset(self, env_ids: np.ndarray | slice) -> None:
        if self._clean:  # nothing to clear (most episodes of a batch of one make no mark)
            return
        put_rows(self.positions, env_ids, np.nan)
        put_rows(self.steps, env_ids, -1)
        put_rows(self.made, env_ids, 0)
        self._shown.changed(env_ids)
        self._clean = every_env(env_ids)

    def none_made(self) -> bool:
        """Whether no balloon has a mark: a result built from marks is NaN everywhere then,
        which a task may return without computing it."""
        return self._clean or not any_true(self.made)

    def drop(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> np.ndarray:
        """Drop the next marker of each balloon that drops one this step (:func:`dropping`), from
        where the step started, straight to the ground; returns who dropped (E, N).

        Most steps drop nothing: they cost one comparison.
        """
        if task_action is None or not any_true(task_action == DROP):
            return self._nobody
        return self.add(dropping(world, left, task_action), world.previous_coords, world)

    def add(
        self, marking: np.ndarray, where: np.ndarray, world: World, ground: bool = True
    ) -> np.ndarray:
        """Record the next mark of the balloons in ``marking`` (E, N) that have one left, at
        ``where`` (3, E, N) — on the ground below it when ``ground`` (a dropped marker falls
        straight down); its step is the step just taken. Returns who marked."""
        marked = marking & (self.made < self.count)
        env, balloon = balloons_where(marked)
        if len(env):
            slot = self.made[env, balloon]
            placed = where[:, env, balloon]
            if ground:
                placed[2] = 0.0
            self.positions[slot, :, env, balloon] = placed.T
            self.steps[slot, env, balloon] = world.steps[env]
            self.made[env, balloon] += 1
            self._shown.changed()
            self._clean = False
        return marked

    def mark(self, number: int) -> np.ndarray:
        """Mark ``number`` (0 for the first) of every balloon, (3, E, N); NaN where not made."""
        return self.positions[number]

    def last(self) -> np.ndarray:
        """Each balloon's latest mark, (3, E, N); NaN where none."""
        index = np.maximum(self.made - 1, 0)
        picked = np.take_along_axis(self.positions, index[None, None], axis=0)[0]
        return np.where(self.made > 0, picked, np.nan)

    def last_step(self) -> np.ndarray:
        """The step of each balloon's latest mark, (E, N); -1 where none."""
        index = np.maximum(self.made - 1, 0)
        picked = np.take_along_axis(self.steps, index[None], axis=0)[0]
        return np.where(self.made > 0, picked, -1)

    def has(self, number: int) -> np.ndarray:
        return self.made > number

    def observe(self) -> np.ndarray:
        """(E, N, K × 4) float32: each mark (x, y, z, 1) once made, zeros before. Read-only,
        and the same array until the marks change (observers share it meanwhile)."""
        return self._shown.value

    def _observation(self) -> np.ndarray:
        """:meth:`observe`'s values, computed from the marks."""
        shown = shown_points(self.positions).transpose(2, 3, 0, 1)  # (E, N, K, 3)
        made = (np.arange(self.count)[None, None] < self.made[..., None])[..., None]
        return np.concatenate([shown, made], axis=-1, dtype=np.float32).reshape(
            *self.made.shape, -1
        )

    def record(self, env: int, balloon: int) -> list[list[float]]:
        """The balloon's marks as plain data: [step, x, y, z] each."""
        return [
            [int(self.steps[k, env, balloon]), *self.positions[k, :, env, balloon].tolist()]
            for k in range(int(self.made[env, balloon]))
        ]

    def state(self) -> dict[str, np.ndarray]:
        return {
            "positions": self.positions.copy(),
            "steps": self.steps.copy(),
            "made": self.made.copy(),
        }

    def restore(self, state: dict[str, Any]) -> None:
        restore_arrays(self, state, ("positions", "steps", "made"))
        self._shown.changed()
        self._clean = False


class BestTrackPoint:
    """The rules' "best valid track point" of each balloon's flight, (E, N): the best value
    (by ``better``) any logged position gave so far, NaN until one did.

    A task logs, each step, what every balloon's position would give as its mark (NaN where
    the point is not valid: before a minimum time, outside a scoring area) and reports the
    better of its mark and :attr:`values` (:meth:`better_of`), as the rules' "the mark or the
    best valid track point" does. It is *result-only* state: it never changes a reward or a
    verdict, so a task that keeps one still judges a flight by where and when it is, and the
    planner's search over positions stays exact (:meth:`ballooncomp.task.Task.verdict_state`).
    It saves and restores with the task (resume state).
    """

    def __init__(self, better: str, shape: tuple[int, int]) -> None:
        if better not in ("smaller", "larger"):
            raise ValueError(f"better must be 'smaller' or 'larger', not {better!r}")
        self._pick = np.fmin if better == "smaller" else np.fmax  # NaN: not a point yet
        self.values = np.full(shape, np.nan)
        self._clean = True  # nothing logged since every environment was reset

    def reset(self, env_ids: np.ndarray | slice) -> None:
        if self._clean:
            return
        put_rows(self.values, env_ids, np.nan)
        self._clean = every_env(env_ids)

    def log(self, point_values: np.ndarray, world: World, flying: np.ndarray | None = None) -> None:
        """Keep ``point_values`` (E, N) where it beats a balloon's best so far, for the balloons
        ``flying`` (default: ``world.alive``) whose point the world says is valid
        (``world.track_valid``: the rules' scoring period)."""
        logged = world.alive if flying is None else flying
        if world.track_valid is not None:
            logged = logged & world.track_valid
        np.copyto(self.values, self._pick(self.values, point_values), where=logged)
        self._clean = False

    def better_of(self, results: np.ndarray) -> np.ndarray:
        """``results`` (E, N), the mark's, each replaced by the best track point where that is
        better or the mark gave none."""
        return self._pick(results, self.values)

    def state(self) -> dict[str, np.ndarray]:
        return {RESULT_ONLY: self.values.copy()}

    def restore(self, state: dict[str, Any]) -> None:
        if RESULT_ONLY not in state:
            raise ValueError(f"the state lacks {RESULT_ONLY!r}")
        copy_into(self.values, state[RESULT_ONLY], RESULT_ONLY)
        self._clean = False


def marker_step(
    marks: Marks,
    world: World,
    left: np.ndarray,
    task_action: np.ndarray | None,
    succeeds: Callable[[], np.ndarray],
) -> TaskStep:
    """The step of a task flown by dropping markers, the catalogue's way: each balloon whose
    task action is :data:`DROP` drops its next marker (:meth:`Marks.drop`); its last marker
    ends its flight, and the sparse reward pays 1 where ``succeeds()`` says the flight's
    result is good — e.g. ``lambda: self.results(world) < self.config.radius`` (a comparison
    with NaN, no result, is false). ``succeeds`` is asked only when a flight ends, for the
    whole batch (E, N).
    """
    marked = marks.drop(world, left, task_action)
    if marked is marks._nobody:  # the common step: nobody dropped
        return TaskStep(np.zeros(marked.shape), marked)
    finished = marked if marks.count == 1 else marked & (marks.made == marks.count)
    if not any_true(finished):
        return TaskStep(np.zeros(finished.shape), finished)
    return TaskStep((finished & succeeds()).astype(np.float64), finished)
