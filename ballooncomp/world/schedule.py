"""Time-varying and randomised wind: schedules of tables over steps, per-episode randomisation.

Both act on station tables only (see :mod:`ballooncomp.world.wind`): a schedule's keyframes share
one geometry, and a randomiser rotates, scales and perturbs a table. So the wind felt by a balloon
and the wind it observes always come from the same numbers.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from ballooncomp.world.wind import WindField


class WindSchedule:
    """Wind tables keyed by step: held until the next keyframe, or blended linearly between them;
    optionally several *members* (an ensemble: soundings, forecast members), one per episode.

    ``steps[0]`` must be 0; after the last keyframe its wind holds. ``fields`` is one sequence
    of keyframe fields, or (``members``) one such sequence per member, all with the same steps.
    """

    def __init__(
        self,
        steps: Sequence[int],
        fields: Sequence[WindField] | None = None,
        interpolation: Literal["hold", "linear"] = "hold",
        *,
        members: Sequence[Sequence[WindField]] | None = None,
    ) -> None:
        members = [list(fields or [])] if members is None else [list(m) for m in members]
        if not members or any(len(steps) != len(m) or not m for m in members):
            raise ValueError("a schedule needs one field per keyframe step, at least one")
        self.steps = np.asarray(steps, dtype=np.int64)
        if self.steps[0] != 0 or np.any(np.diff(self.steps) <= 0):
            raise ValueError(f"keyframe steps must start at 0 and increase, got {list(steps)}")
        first = members[0][0]
        for field in (field for member in members for field in member):
            if not first.same_geometry(field):
                raise ValueError(
                    "every keyframe and member must use the same stations and lookup as the first"
                )
        if interpolation not in ("hold", "linear"):
            raise ValueError(f"interpolation must be 'hold' or 'linear', got {interpolation!r}")
        self.geometry = first
        self.interpolation = interpolation
        #: (M, K, S): member × keyframe × station
        self.tables = np.stack([np.stack([field.table for field in m]) for m in members])

    @property
    def num_members(self) -> int:
        return len(self.tables)

    @property
    def varies(self) -> bool:
        """Whether the wind changes with the step (more than one keyframe)."""
        return len(self.steps) > 1

    def table_at(self, step: np.ndarray, member: np.ndarray | None = None) -> np.ndarray:
        """Tables for each environment's step count (and member, default 0), shape (E, S)."""
        step = np.asarray(step)
        member = np.zeros(len(step), dtype=np.intp) if member is None else member
        key = np.searchsorted(self.steps, step, side="right") - 1
        if self.interpolation == "hold" or len(self.steps) == 1:
            return self.tables[member, key]
        following = np.minimum(key + 1, len(self.steps) - 1)
        span = np.maximum(self.steps[following] - self.steps[key], 1)
        frac = np.where(following > key, (step - self.steps[key]) / span, 0.0)
        return (
            self.tables[member, key] * (1.0 - frac[:, None])
            + self.tables[member, following] * frac[:, None]
        )


class Perturbation(NamedTuple):
    """One episode's wind changes (see :class:`WindRandomization`); from :meth:`draw_many`,
    each with a leading axis, one row per environment."""

    factor: complex | np.ndarray  # the whole field's rotation and scale
    noise: np.ndarray  # (S,) complex, added to each station
    profile: np.ndarray | None  # (S,) complex per-station factors correlated in altitude
    drift: complex | np.ndarray | None  # (rotation per step, radians) + i (speed change per step)


@dataclass(frozen=True)
class WindRandomization:
    """Per-episode changes to the wind, drawn from the environment's generator.

    Each episode the whole field is turned by an angle uniform in ±``rotation_deg``, its speeds
    multiplied by a factor uniform in ``speed_scale``, and each station's (u, v) moved by a
    uniform amount in ±``noise`` per component.

    What a forecast error looks like, on top: each altitude's wind turned by a Gaussian angle of
    standard deviation ``layer_rotation_deg`` and scaled by 1 + a Gaussian of standard deviation
    ``layer_speed_sd`` (clipped to [0, 1 + 3 sd]), both correlated in altitude with correlation
    exp(−Δz / ``correlation``) (an AR(1) sequence up the column, exact for that correlation); and
    a drift over time: by step ``drift_steps`` the wind has turned by an angle uniform in
    ±``drift_deg`` and its speed changed by a fraction uniform in ±``drift_speed``, linearly.
    """

    rotation_deg: float = 0.0
    speed_scale: tuple[float, float] = (1.0, 1.0)
    noise: float = 0.0
    layer_rotation_deg: float = 0.0
    layer_speed_sd: float = 0.0
    correlation: float = 0.25
    drift_deg: float = 0.0
    drift_speed: float = 0.0
    drift_steps: int = 1

    @property
    def layered(self) -> bool:
        return self.layer_rotation_deg > 0 or self.layer_speed_sd > 0

    @property
    def drifts(self) -> bool:
        return self.drift_deg > 0 or self.drift_speed > 0

    @property
    def largest_factor(self) -> float:
        """The most a station's speed can be multiplied by."""
        layer = 1.0 + 3.0 * self.layer_speed_sd
        return self.speed_scale[1] * layer * (1.0 + self.drift_speed)

    def draw(self, rng: np.random.Generator, altitudes: np.ndarray) -> Perturbation:
        """One episode's changes for stations at ``altitudes`` (S,): table' = factor · profile ·
        table + noise, turned and scaled by the drift as steps pass."""
        drawn = self.draw_many([rng], altitudes)
        return Perturbation(*(None if part is None else part[0] for part in drawn))

    def draw_many(self, rngs: Sequence[np.random.Generator], altitudes: np.ndarray) -> Perturbation:
        """:meth:`draw` for several environments, each from its own generator: the same
        numbers, with one axis more (one row per generator).

        Each generator gives its raw numbers in turn; the arithmetic is done for all at once.
        The draws of the first three parameters come first and in the same order as before the
        others existed, so their seeded episodes are unchanged.
        """
        count = len(altitudes)
        where = mixing = None
        levels = 0
        if self.layered:
            where, mixing = layer_basis(np.ascontiguousarray(altitudes).tobytes(), self.correlation)
            levels = len(mixing)
        # One call per generator: rng.uniform(low, high) is low + (high − low) · rng.random(),
        # so these uniforms are the very numbers the separate draws gave; the layers' normals
        # come from further uniforms (Box–Muller), the drift's last.
        size = 2 + 2 * count + 4 * levels + (2 if self.drifts else 0)
        raw = np.array([rng.random(size) for rng in rngs]).reshape(len(rngs), size)
        angle = np.deg2rad(-self.rotation_deg + 2 * self.rotation_deg * raw[:, 0])
        low, high = self.speed_scale
        factor = (low + (high - low) * raw[:, 1]) * np.exp(1j * angle)
        noise = (-self.noise + 2 * self.noise * raw[:, 2 : 2 + 2 * count]).reshape(-1, count, 2)
        profile = drift = None
        if mixing is not None:
            first, second = np.split(raw[:, 2 + 2 * count : 2 + 2 * count + 4 * levels], 2, axis=1)
            normals = np.sqrt(-2.0 * np.log1p(-first)) * np.cos(2 * np.pi * second)  # (k, 2L)
            correlated = normals.reshape(-1, 2, levels) @ mixing.T  # (k, 2, L), up the column
            turn, stretch = correlated[:, 0, where], correlated[:, 1, where]
            speed = np.clip(1.0 + self.layer_speed_sd * stretch, 0.0, 1.0 + 3 * self.layer_speed_sd)
            profile = speed * np.exp(1j * np.deg2rad(self.layer_rotation_deg) * turn)
        if self.drifts:
            total = (-1.0 + 2.0 * raw[:, -2:]) * (np.deg2rad(self.drift_deg), self.drift_speed)
            drift = (total[:, 0] + 1j * total[:, 1]) / self.drift_steps
        return Perturbation(factor, noise[..., 0] + 1j * noise[..., 1], profile, drift)


@functools.lru_cache(maxsize=64)
def layer_basis(altitudes: bytes, length: float) -> tuple[np.ndarray, np.ndarray]:
    """For station altitudes (float64 bytes): each station's level among the distinct ones, and
    the (L, L) matrix that turns L independent standard normals into the AR(1) sequence up the
    levels, x_k = ρ_k x_{k−1} + √(1 − ρ_k²) ε_k with ρ_k = exp(−Δz / length): unit variance and
    correlation exp(−|Δz| / length) between any two levels. Computed once per wind."""
    levels, where = np.unique(np.frombuffer(altitudes, dtype=np.float64), return_inverse=True)
    rho = np.exp(-np.diff(levels) / length)
    mixing = np.zeros((len(levels), len(levels)))
    mixing[0, 0] = 1.0
    for k in range(1, len(levels)):
        mixing[k] = rho[k - 1] * mixing[k - 1]
        mixing[k, k] = np.sqrt(1.0 - rho[k - 1] ** 2)
    mixing.flags.writeable = where.flags.writeable = False
    return where, mixing


def drift_factor(drift: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Each environment's drift after ``steps``: its rotation and speed change, complex (E,)."""
    return np.exp(1j * drift.real * steps) * np.maximum(1.0 + drift.imag * steps, 0.0)
