"""Recording flights: each balloon's positions since its launch, for figures and flight records.

One recorder serves every front end (for ``render``) and the rollouts (for flight records). It
keeps one snapshot of all positions per event — a step of the world, or a launch of some of its
environments — and per balloon the snapshot of its launch and of its flight's end, so recording
costs one copy per event whatever the size of the batch.
"""

from __future__ import annotations

import numpy as np

from ballooncomp.world import World


class Tracks:
    """Positions of every balloon of a world, step by step, from each launch to each landing."""

    def __init__(self, world: World) -> None:
        self.world = world
        shape = (world.num_envs, world.num_balloons)
        self._frames: list[np.ndarray] = []  # (3, E, N) per event
        self._actions: list[np.ndarray | None] = []  # per frame: the step's actions (E, N, ...)
        self._first = 0  # the number of the first frame still kept
        self._start = np.zeros(shape, dtype=np.int64)  # the frame of each balloon's launch
        self._end = np.full(shape, -1, dtype=np.int64)  # the frame its flight ended at; -1: flying

    def launch(self, env_ids: np.ndarray | slice) -> None:
        """The envs in ``env_ids`` launched: their balloons' tracks start from where they are."""
        self._add(None)
        self._start[env_ids] = self._first + len(self._frames) - 1
        self._end[env_ids] = -1
        self._forget()

    def step(self, ended: np.ndarray, actions: np.ndarray) -> None:
        """The world stepped with ``actions`` (E, N, ...); ``ended`` (E, N): flights that ended."""
        world = self.world
        first = np.flatnonzero(world.steps == 1)
        # A task may move a balloon's launch point at its first step (a launch chosen by the
        # pilot): the track starts where that step started.
        if len(first):
            starts = self._start[first]  # (k, N) each balloon's launch frame
            for frame in np.unique(starts).tolist():
                rows, balloons = np.nonzero(starts == frame)
                envs = first[rows]
                launch = self._frames[frame - self._first]
                launch[:, envs, balloons] = world.previous_coords[:, envs, balloons]
        self._add(np.array(actions))
        self._end[ended & (self._end < 0)] = self._first + len(self._frames) - 1

    def _add(self, actions: np.ndarray | None) -> None:
        self._frames.append(self.world.coords.copy())
        self._actions.append(actions)

    def _forget(self) -> None:
        """Drop the frames no track needs any more: those before every track's launch."""
        oldest = int(self._start.min())
        if oldest > self._first:
            del self._frames[: oldest - self._first]
            del self._actions[: oldest - self._first]
            self._first = oldest

    def _steps_of(self, env: int, balloon: int) -> list[int]:
        """The frames of the balloon's flight after its launch frame: the steps it flew."""
        start = int(self._start[env, balloon]) - self._first
        end = int(self._end[env, balloon])
        stop = len(self._frames) if end < 0 else end - self._first + 1
        return [i for i in range(start + 1, stop) if self._actions[i] is not None]

    def path(self, env: int, balloon: int = 0) -> np.ndarray:
        """The balloon's positions from its launch to the end of its flight (or now), (T + 1, 3)."""
        frames = [int(self._start[env, balloon]) - self._first, *self._steps_of(env, balloon)]
        return np.array([self._frames[i][:, env, balloon] for i in frames])

    def actions(self, env: int, balloon: int = 0) -> np.ndarray:
        """The actions the balloon flew with, (T,) or (T, 2) with a task action."""
        steps = self._steps_of(env, balloon)
        return np.array([self._actions[i][env, balloon] for i in steps], dtype=np.int64)
