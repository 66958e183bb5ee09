"""What pilots read off a wind: its profile and hodograph, and the steering table.

``wind_columns`` samples any scenario's wind (layers, grids, stations, soundings, model grids,
schedules, ensembles, perturbed draws) in a vertical column through the launch point, through
the world itself, so the figure shows exactly the wind balloons feel. ``steering`` flies a
balloon held at each altitude band and says where it drifts.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ballooncomp.core.errors import UserError
from ballooncomp.core.files import output_path
from ballooncomp.scenario import Scenario
from ballooncomp.weather import Profile
from ballooncomp.weather.profile import to_direction
from ballooncomp.world import World
from ballooncomp.world.site import KNOT, Site

#: heights at which a scenario's column is sampled (cube z)
SAMPLES = np.linspace(0.0, 1.0, 121)


@dataclass(frozen=True)
class Columns:
    """Wind in vertical columns: heights (L,) and (u, v) per column (C, L); units in ``units``."""

    height: np.ndarray
    u: np.ndarray
    v: np.ndarray
    labels: list[str]
    metres: bool  # heights in m MSL and winds in m/s (else cube z and cube units per step)
    title: str


def profile_columns(profile: Profile, up_to: float | None = None) -> Columns:
    """A sounding file's own levels (up to ``up_to`` m MSL), in metres and m/s."""
    label = profile.label or "sounding"
    keep = profile.height_m <= (np.inf if up_to is None else up_to)
    if keep.sum() < 2:
        raise UserError(
            f"--up-to {up_to:g} m keeps fewer than two of the sounding's levels, which start "
            f"at {profile.height_m[0]:.0f} m MSL; give a greater height"
        )
    return Columns(
        profile.height_m[keep],
        profile.u_ms[None, keep],
        profile.v_ms[None, keep],
        [label],
        True,
        label,
    )


def wind_columns(scenario: Scenario, step: int = 0, draws: int = 0, seed: int = 0) -> Columns:
    """The scenario's wind above the launch point at ``step``: each ensemble member's, and
    ``draws`` perturbed episodes' when the wind is randomised (seeded by ``seed``)."""
    wind = scenario.build_wind()
    members = wind.num_members
    columns, labels = [], []
    plain = World(wind, members, 1, max_steps=scenario.max_steps + step + 1)
    plain.set_members(np.arange(members))
    plain.set_steps(step)
    columns.append(_column(plain, scenario))
    labels += ["wind"] if members == 1 else [f"member {m + 1}" for m in range(members)]
    if draws and scenario.wind_randomization is not None:
        randomised = World(
            wind,
            draws,
            1,
            max_steps=scenario.max_steps + step + 1,
            randomization=scenario.wind_randomization.build(scenario.max_steps),
        )
        rngs = [np.random.default_rng([seed, n]) for n in range(draws)]
        randomised.reset(slice(None), np.array(scenario.balloon.start), 0.0, rngs)
        randomised.set_steps(step)
        columns.append(_column(randomised, scenario))
        labels += [f"perturbed {n + 1}" for n in range(draws)]
    table = np.concatenate(columns)
    site = scenario.build_site()
    when = f" at step {step}" if step else ""
    title = f"{scenario.name}: wind above the launch point{when}"
    if site is None:
        return Columns(SAMPLES, table.real, table.imag, labels, False, title)
    ms = site.wind_ms(table)
    return Columns(site.altitude_m(SAMPLES), ms[..., 0], ms[..., 1], labels, True, title)


def _column(world: World, scenario: Scenario) -> np.ndarray:
    x, y, _ = scenario.balloon.start
    count = len(SAMPLES)
    coords = np.stack([np.full(count, x), np.full(count, y), SAMPLES])[:, None, :].repeat(
        world.num_envs, axis=1
    )
    return world.wind_at(coords)


def draw_wind(columns: Columns, path: str | Path) -> Path:
    """Direction and speed against altitude, and the hodograph, as PNG."""
    from matplotlib.figure import Figure

    path = output_path(path, ".png")
    figure = Figure(figsize=(12.0, 4.4), dpi=110, layout="constrained")
    direction_axes, speed_axes, hodograph = (figure.add_subplot(1, 3, n) for n in (1, 2, 3))
    height_label = "altitude (m MSL)" if columns.metres else "z (cube)"
    speed_unit = "m/s" if columns.metres else "cube units per step"
    many = len(columns.labels) > 1
    for number, label in enumerate(columns.labels):
        u, v, h = columns.u[number], columns.v[number], columns.height
        direction, speed = to_direction(u, v)
        style = {"lw": 1.0 if many else 1.8, "alpha": 0.7 if many else 1.0, "label": label}
        # break the direction line at the 360°/0° seam instead of drawing across the panel
        jumps = np.abs(np.diff(direction)) > 180.0
        direction = direction.copy()
        shown = np.insert(direction, np.flatnonzero(jumps) + 1, np.nan)
        heights = np.insert(h, np.flatnonzero(jumps) + 1, np.nan)
        line = direction_axes.plot(shown, heights, **style)[0]
        speed_axes.plot(speed, h, color=line.get_color(), **{**style, "label": None})
        hodograph.plot(u, v, color=line.get_color(), **{**style, "label": None})
        if number == 0:
            marks = np.linspace(0, len(h) - 1, min(len(h), 6)).round().astype(int)
            for k in marks:
                hodograph.annotate(
                    f"{h[k]:.0f}" if columns.metres else f"{h[k]:.2f}",
                    (u[k], v[k]),
                    fontsize=7,
                    xytext=(3, 3),
                    textcoords="offset points",
                )
    direction_axes.set(
        xlim=(0, 360),
        xticks=range(0, 361, 90),
        xlabel="direction the wind comes from (°)",
        ylabel=height_label,
        title="direction",
    )
    speed_axes.set(xlabel=f"speed ({speed_unit})", ylabel=height_label, title="speed")
    speed_axes.set_xlim(left=0)
    if columns.metres:
        speed_axes.secondary_xaxis(
            "top", functions=(lambda ms: ms / KNOT, lambda kt: kt * KNOT)
        ).set_xlabel("knots")
    limit = max(float(np.hypot(columns.u, columns.v).max()), 1e-9) * 1.1
    hodograph.axhline(0, color="0.7", lw=0.8)
    hodograph.axvline(0, color="0.7", lw=0.8)
    hodograph.set(
        xlim=(-limit, limit),
        ylim=(-limit, limit),
        aspect="equal",
        xlabel=f"u, towards east ({speed_unit})",
        ylabel=f"v, towards north ({speed_unit})",
        title="hodograph (heights marked)",
    )
    if many or columns.labels[0] != "wind":
        direction_axes.legend(fontsize=7, loc="best")
    figure.suptitle(columns.title)
    figure.savefig(path)
    return path


@dataclass(frozen=True)
class Band:
    """Where a balloon held at one altitude drifts over the steering time."""

    z: float  # cube altitude
    wind: complex  # the wind there at the start, cube units per step
    drift: complex  # displacement, cube units
    left: bool  # it drifted out of the area


def steering(
    scenario: Scenario, minutes: float, bands: int, member: int = 0
) -> tuple[list[Band], int]:
    """For ``bands`` altitudes evenly spaced floor to ceiling, the drift of a balloon held there
    from the launch point over ``minutes`` (steps without a site), and the steps flown; in an
    ensemble's ``member`` (0-based), in the wind before any per-episode perturbation."""
    site = scenario.build_site()
    steps = (
        max(1, round(minutes * 60.0 / site.step_s)) if site is not None else max(1, round(minutes))
    )
    wind = scenario.build_wind()
    members = wind.num_members
    if not 0 <= member < members:
        raise UserError(
            f"--member {member + 1}: the wind has {members} member(s); give 1 to {members}"
        )
    world = World(wind, bands, 1, max_steps=steps + 1, actions=3, bounds_tolerance=np.inf)
    z = np.linspace(0.0, 1.0, bands)
    x, y, _ = scenario.balloon.start
    start = np.stack([np.full(bands, x), np.full(bands, y), z], axis=-1)[:, None, :]
    # an ensemble's reset draws a member from each generator: chosen below instead
    world.reset(slice(None), start, 0.0, [np.random.default_rng(0)] * bands)
    world.set_members(member)
    wind = world.wind_at(world.coords.copy())[:, 0]
    inside = np.ones(bands, dtype=bool)
    hold = np.ones((bands, 1), dtype=np.intp)
    for _ in range(steps):
        world.step(hold)
        here = world.coords[:2, :, 0]
        inside &= ((here >= 0.0) & (here <= 1.0)).all(axis=0)
    drift = (world.coords[0, :, 0] - x) + 1j * (world.coords[1, :, 0] - y)
    return [
        Band(float(z[n]), complex(wind[n]), complex(drift[n]), not bool(inside[n]))
        for n in range(bands)
    ], steps


def bearing(vector: complex) -> float:
    """The direction of a displacement, degrees clockwise from north (0 = north, 90 = east)."""
    return float(np.rad2deg(np.arctan2(vector.real, vector.imag)) % 360.0)


def steering_rows(
    bands: list[Band], site: Site | None, steps: int
) -> tuple[list[str], list[list[str]]]:
    """The steering table as text: its header and one row per band, highest first."""
    if site is None:
        header = ["z", "wind from", "speed /step", "drift", "towards", "Δx, Δy"]
    else:
        header = [
            "m MSL",
            "m AGL",
            "wind from",
            "kt",
            "drift km",
            "towards",
            "km/h",
            "east, north km",
        ]
    rows = []
    for band in reversed(bands):
        wind_from = (bearing(band.wind) + 180.0) % 360.0
        towards = f"{bearing(band.drift):03.0f}°"
        if site is None:
            end = (
                "leaves the cube"
                if band.left
                else f"{band.drift.real:+.3f}, {band.drift.imag:+.3f}"
            )
            rows.append(
                [
                    f"{band.z:.2f}",
                    f"{wind_from:03.0f}°",
                    f"{abs(band.wind):.4f}",
                    f"{abs(band.drift):.3f}",
                    towards,
                    end,
                ]
            )
            continue
        height = float(site.altitude_m(band.z))
        speed_kt = abs(band.wind) * site.size_m / site.step_s / KNOT
        metres = abs(band.drift) * site.size_m
        hours = steps * site.step_s / 3600.0
        east, north = band.drift.real * site.size_m / 1000, band.drift.imag * site.size_m / 1000
        end = "out of the area" if band.left else f"{east:+.1f}, {north:+.1f}"
        rows.append(
            [
                f"{height:.0f}",
                f"{round(height - site.ground_m) or 0}",
                f"{wind_from:03.0f}°",
                f"{speed_kt:.0f}",
                f"{metres / 1000:.1f}",
                towards,
                f"{metres / 1000 / hours:.1f}",
                end,
            ]
        )
    return header, rows
