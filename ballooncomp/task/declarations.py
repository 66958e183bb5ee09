"""Declarations: a goal or a launch point the pilot chooses, before launch or in flight.

A choice is discretised: K candidate points, each made of a direction and a distance from a
centre (the launch point for a Pilot Declared Goal, the balloon for a Fly On, the goal for a Fly
In's launch), so that the choice is one more value of the task's own action. :func:`ring` makes
the candidates' offsets; :func:`candidates_around` places them around per-balloon centres and
says which are valid (inside the cube); :class:`Declaration` keeps each balloon's choice,
where and when it was made, and shows it in the observation as (x, y, z, declared).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ballooncomp.world import World, restore_arrays

#: numbers a declaration shows in the observation: x, y, z, and 1 once declared
DECLARED_SIZE = 4


def ring(distances: Sequence[float], directions: int, first_deg: float = 0.0) -> np.ndarray:
    """Horizontal offsets (K, 2): every distance in ``directions`` evenly spaced directions,
    counter-clockwise from +x starting at ``first_deg`` (the order: direction-major)."""
    angles = np.deg2rad(first_deg + 360.0 * np.arange(directions) / directions)
    unit = np.stack([np.cos(angles), np.sin(angles)], axis=-1)  # (D, 2)
    return (unit[:, None, :] * np.asarray(distances, dtype=np.float64)[None, :, None]).reshape(
        -1, 2
    )


def candidates_around(centre: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Candidate points on the ground around centres (3, ...): (K, 3, ...) points and (K, ...)
    validity (inside the cube). Invalid points are clipped into the cube, so they can be shown."""
    shape = centre.shape[1:]
    points = np.zeros((len(offsets), 3, *shape))
    points[:, 0] = centre[0] + offsets[:, 0].reshape(-1, *([1] * len(shape)))
    points[:, 1] = centre[1] + offsets[:, 1].reshape(-1, *([1] * len(shape)))
    valid = ((points[:, :2] >= 0.0) & (points[:, :2] <= 1.0)).all(axis=1)
    return np.clip(points, 0.0, 1.0), valid


class Declaration:
    """Each balloon's declared point of an (E, N) batch: NaN until declared (no result then,
    by plain arithmetic), the candidate chosen (-1: none) and the step it was declared at."""

    def __init__(self, shape: tuple[int, int]) -> None:
        self.point = np.full((3, *shape), np.nan)
        self.chosen = np.full(shape, -1, dtype=np.int64)
        self.step = np.full(shape, -1, dtype=np.int64)

    def reset(self, env_ids: np.ndarray | slice) -> None:
        self.point[:, env_ids] = np.nan
        self.chosen[env_ids] = -1
        self.step[env_ids] = -1

    @property
    def made(self) -> np.ndarray:
        return self.chosen >= 0

    def declare(
        self, choosing: np.ndarray, index: np.ndarray, candidates: np.ndarray, world: World
    ) -> np.ndarray:
        """Balloons in ``choosing`` (E, N) that have not declared choose candidate ``index``
        (E, N) of ``candidates`` (K, 3, E, N) or (K, 3); returns who declared."""
        new = choosing & ~self.made
        env, balloon = np.nonzero(new)
        if len(env):
            picked = index[env, balloon]
            if candidates.ndim == 2:
                self.point[:, env, balloon] = candidates[picked].T
            else:
                self.point[:, env, balloon] = candidates[picked, :, env, balloon].T
            self.chosen[env, balloon] = picked
            self.step[env, balloon] = world.steps[env]
        return new

    def observe(self) -> np.ndarray:
        """(E, N, 4) float32: the declared point (0 until declared) and the declared flag."""
        shown = np.nan_to_num(self.point, nan=0.0).transpose(1, 2, 0)
        return np.concatenate([shown, self.made[..., None]], axis=-1).astype(np.float32)

    def record(self, env: int, balloon: int) -> dict[str, Any] | None:
        if self.chosen[env, balloon] < 0:
            return None
        return {
            "step": int(self.step[env, balloon]),
            "candidate": int(self.chosen[env, balloon]),
            "point": self.point[:, env, balloon].tolist(),
        }

    def state(self) -> dict[str, np.ndarray]:
        return {"point": self.point.copy(), "chosen": self.chosen.copy(), "step": self.step.copy()}

    def restore(self, state: dict[str, Any]) -> None:
        restore_arrays(self, state, ("point", "chosen", "step"))
