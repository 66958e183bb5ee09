"""Figures of trained agents: flights on the x–z plane (the paper's Figure 4) and videos.

Matplotlib (and moviepy for videos) are imported inside the functions that draw, so that
importing this module does not load them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ballooncomp.core.errors import UserError
from ballooncomp.envs.vector import BalloonVectorEnv
from ballooncomp.scenario import Scenario
from ballooncomp.train.evaluate import Actor
from ballooncomp.train.ppo import flatten_observation


@dataclass
class Flight:
    """One episode flown by an agent: positions (T + 1, 3), its reward and length."""

    positions: np.ndarray
    reward: float

    @property
    def steps(self) -> int:
        return len(self.positions) - 1


def fly_until_success(
    actor: Actor, scenario: Scenario, attempts: int = 50, seed: int = 0
) -> tuple[Flight, int]:
    """Fly up to ``attempts`` episodes side by side; the first successful one (or the best),
    and how many of the attempts succeeded."""
    envs = BalloonVectorEnv(attempts, scenario, autoreset_mode="disabled")
    observation, info = envs.reset(seed=seed)
    rng = np.random.default_rng([seed, 2])
    paths = [[p] for p in info["position"]]
    rewards = np.zeros(attempts)
    flying = np.ones(attempts, dtype=bool)
    while flying.any():
        actions = actor(flatten_observation(observation), rng)
        observation, reward, terminated, truncated, info = envs.step(actions)
        for env in np.flatnonzero(flying):
            paths[env].append(info["position"][env])
        rewards += reward * flying
        flying &= ~(terminated | truncated)
        if not flying.all():  # finished envs sit still until all are done
            envs.reset(options={"reset_mask": ~flying & (terminated | truncated)})
    successes = int((rewards > 0).sum())
    best = int(np.argmax(rewards)) if successes == 0 else int(np.flatnonzero(rewards > 0)[0])
    return Flight(np.array(paths[best]), float(rewards[best])), successes


def xz_panels(
    flights: Sequence[tuple[str, Flight, Scenario]], path: str | Path, title: str = ""
) -> Path:
    """One x–z panel per flight, with the goals and the station winds: the paper's Figure 4."""
    from matplotlib.figure import Figure

    from ballooncomp.envs.simulator import Simulator

    count = len(flights)
    figure = Figure(figsize=(3.2 * count, 3.4), dpi=110, layout="constrained")
    for number, (label, flight, scenario) in enumerate(flights):
        axes = figure.add_subplot(1, count, number + 1)
        sim = Simulator(scenario)
        stations = sim.world.wind.stations
        winds = sim.world.station_winds()[0]
        scale = 0.12 / max(float(np.abs(winds[:, 0]).max()), 1e-12)
        axes.quiver(
            stations[:, 0],
            stations[:, 2],
            winds[:, 0] * scale,
            np.zeros(len(stations)),
            color="tab:blue",
            angles="xy",
            scale_units="xy",
            scale=1,
            width=0.008,
        )
        for goal in sim.task.goal_points():
            axes.plot(goal[0], goal[2], "*", color="tab:green", markersize=12)
        axes.plot(
            flight.positions[:, 0], flight.positions[:, 2], "-o", color="tab:red", ms=2.5, lw=1.2
        )
        axes.plot(*flight.positions[0, [0, 2]], "o", color="black", ms=4)
        outcome = f"{flight.steps} steps" + ("" if flight.reward > 0 else ", no success")
        axes.set(
            xlim=(-0.05, 1.05),
            ylim=(-0.05, 1.05),
            xlabel="x",
            ylabel="z",
            title=f"{label}\n{outcome}",
        )
        axes.set_aspect("equal")
    if title:
        figure.suptitle(title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    return path


def flight_video(flight: Flight, scenario: Scenario, path: str | Path, fps: int = 8) -> Path:
    """An MP4 of one flight in the three-panel view (needs the [video] extra: moviepy)."""
    try:
        from moviepy import ImageSequenceClip
    except ImportError:
        try:
            from moviepy.editor import ImageSequenceClip  # moviepy 1.x
        except ImportError:
            raise UserError(
                "MP4 output needs the [video] extra: pip install -e '.[video]'"
            ) from None
    from ballooncomp.envs.render import figure_of
    from ballooncomp.envs.simulator import Simulator

    sim = Simulator(scenario)
    figure = figure_of(sim)
    frames = [figure.draw([flight.positions[: step + 1]]) for step in range(len(flight.positions))]
    clip = ImageSequenceClip(frames, fps=fps)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    clip.write_videofile(str(path), logger=None)
    return path


def render_run(
    run: Path,
    versions: Sequence[int] | None = None,
    path: str | Path = "flights.png",
    attempts: int = 50,
    seed: int = 0,
) -> Path:
    """Fly agent versions of a run on their own tasks and draw them (PNG) or film one (MP4)."""
    from ballooncomp.pilots.flights import figure_path
    from ballooncomp.scenario import load_scenario
    from ballooncomp.train import rundir
    from ballooncomp.train.evaluate import actor_of, load_policy

    run = rundir.require_run(run)
    available = rundir.versions(run)
    if not versions:
        # As the paper's Figure 4 (tasks 1, 2, 6, 10 of ten): up to four across the curriculum.
        picks = np.unique(
            np.round(np.linspace(0, len(available) - 1, min(4, len(available)))).astype(int)
        )
        versions = [available[i] for i in picks] if available else []
    path = Path(path)
    video = path.suffix.lower() == ".mp4"
    if video and len(versions) != 1:
        versions = versions[-1:]
    flights = []
    for version in versions:
        policy, checkpoint = load_policy(run, version)
        scenario = load_scenario(checkpoint["scenario"])
        actor = actor_of(policy, False, checkpoint["agent"]["num_actions"])
        flight, _ = fly_until_success(actor, scenario, attempts, seed)
        value = checkpoint["value"]
        label = (
            f"version {version}: {value:.4g}"
            if isinstance(value, (int, float))
            else f"version {version}"
        )
        flights.append((label, flight, scenario))
    if not flights:
        raise UserError(f"{run} has no agent checkpoints yet")
    if video:
        return flight_video(flights[0][1], flights[0][2], path)
    return xz_panels(
        flights, figure_path(path), title=f"{Path(run).name}: flights of agent versions"
    )
