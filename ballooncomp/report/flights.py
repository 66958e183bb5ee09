"""Figures of flights: the three panels of one or more flights, flights on the x–z plane (the
paper's Figure 4), videos, and the flights of a run's agents.

Matplotlib (and moviepy for videos) are imported inside the functions that draw, so that
importing this module does not load them.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ballooncomp.core.errors import UserError
from ballooncomp.core.files import output_path
from ballooncomp.envs.rollout import ALONE, Fleet, Flight, Pilot, Rollout
from ballooncomp.envs.simulator import Simulator
from ballooncomp.scenario import Scenario

if TYPE_CHECKING:
    from ballooncomp.train.runner import Trial


def fly_one(scenario: Scenario, pilot: Pilot, seed: int = 0, fleet: Fleet = ALONE) -> Flight:
    """One recorded episode of ``scenario`` flown by ``pilot`` (the first balloon's, in a
    world of ``fleet``, all flown by the pilot)."""
    rollout = Rollout(fleet.simulator(scenario, 1), pilot, seed=seed, restart=False)
    return rollout.run_each()[0]


def fly_until_success(
    pilot: Pilot, scenario: Scenario, attempts: int = 50, seed: int = 0, fleet: Fleet = ALONE
) -> tuple[Flight, int]:
    """Fly ``attempts`` episodes side by side (each in a world of ``fleet``, every balloon's
    flight an attempt); the first successful one (by environment, then balloon), or the one
    with the most reward, and how many of the attempts succeeded."""
    sim = fleet.simulator(scenario, attempts)
    rollout = Rollout(sim, pilot, seed=seed, rng=np.random.default_rng([seed, 2]), restart=False)
    flights = rollout.run_each()
    successful = [flight for flight in flights if flight.success]
    best = successful[0] if successful else max(flights, key=lambda flight: flight.reward)
    return best, len(successful)


def draw_flights(
    scenario: Scenario,
    flights: Sequence[Flight],
    path: str | Path,
    labels: Sequence[str] | None = None,
) -> Path:
    """The three-panel figure (3-D, x–y, x–z) of flights of one scenario, as PNG."""
    from ballooncomp.envs.render import figure_of

    path = output_path(path, ".png")
    figure = figure_of(Simulator(scenario), dpi=110)
    figure.draw([flight.positions for flight in flights], labels)
    figure.save(str(path))
    return path


def xz_panels(
    flights: Sequence[tuple[str, Flight, Scenario]], path: str | Path, title: str = ""
) -> Path:
    """One x–z panel per flight, with the goals and the station winds: the paper's Figure 4."""
    from matplotlib.figure import Figure

    from ballooncomp.envs.render import site_ticks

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
        for goal in sim.task.drawing().goals:
            axes.plot(goal[0], goal[2], "*", color="tab:green", markersize=12)
        axes.plot(
            flight.positions[:, 0], flight.positions[:, 2], "-o", color="tab:red", ms=2.5, lw=1.2
        )
        axes.plot(*flight.positions[0, [0, 2]], "o", color="black", ms=4)
        outcome = f"{flight.steps} steps" + ("" if flight.success else ", no success")
        axes.set(
            xlim=(-0.05, 1.05),
            ylim=(-0.05, 1.05),
            xlabel="x",
            ylabel="z",
            title=f"{label}\n{outcome}",
        )
        axes.set_aspect("equal")
        site_ticks(axes, scenario.build_site(), "x", "y")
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

    figure = figure_of(Simulator(scenario))
    frames = [figure.draw([flight.positions[: step + 1]]) for step in range(len(flight.positions))]
    clip = ImageSequenceClip(frames, fps=fps)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    clip.write_videofile(str(path), logger=None)
    return path


def agent_flights(
    run: Path,
    versions: Sequence[int] | None = None,
    attempts: int = 50,
    seed: int = 0,
) -> list[tuple[str, Flight, Scenario]]:
    """Agent versions of a run, each flown on its own task (a successful flight where one is
    found within ``attempts``): (label, flight, scenario); by default up to four across the
    curriculum, as the paper's Figure 4 (tasks 1, 2, 6, 10 of ten)."""
    from ballooncomp.train import rundir
    from ballooncomp.train.evaluate import agent_fleet, checkpoint_scenario, load_policy, pilot_of

    run = rundir.require_run(run)
    available = rundir.versions(run)
    if not versions:
        picks = np.unique(
            np.round(np.linspace(0, len(available) - 1, min(4, len(available)))).astype(int)
        )
        versions = [available[i] for i in picks] if available else []
    flights = []
    for version in versions:
        policy, checkpoint = load_policy(run, version)
        fleet = agent_fleet(checkpoint)  # alone, or the fleet it learned to observe
        scenario = checkpoint_scenario(run, version, checkpoint, fleet.balloons)
        pilot = pilot_of(policy, False, scenario)
        flight, _ = fly_until_success(pilot, scenario, attempts, seed, fleet)
        value = checkpoint["value"]
        label = (
            f"version {version}: {value:.4g}"
            if isinstance(value, (int, float))
            else f"version {version}"
        )
        flights.append((label, flight, scenario))
    if not flights:
        raise UserError(f"{run} has no agent checkpoints yet")
    return flights


def render_run(
    run: Path,
    versions: Sequence[int] | None = None,
    path: str | Path = "flights.png",
    attempts: int = 50,
    seed: int = 0,
) -> Path:
    """Fly agent versions of a run on their own tasks and draw them (PNG) or film one (MP4)."""
    path = Path(path)
    video = path.suffix.lower() == ".mp4"
    if video and versions and len(versions) != 1:
        versions = list(versions)[-1:]
    flights = agent_flights(run, versions, attempts, seed)
    if video:
        return flight_video(flights[-1][1], flights[-1][2], path)
    return xz_panels(
        flights, output_path(path, ".png"), title=f"{Path(run).name}: flights of agent versions"
    )


def learned_and_planned(trial: Trial, path: str | Path) -> Path:
    """A trial's final agent flying its final task greedily, beside the planner's shortest
    flight of the same episode (the one the trial's seed draws, where the task draws them); the
    planner's is left out, and the title says so, where it has none (a wind drawn per episode,
    no flight that succeeds). The agent is the trial's own, in memory."""
    from ballooncomp.pilots.scripted import planned_pilot
    from ballooncomp.train.evaluate import pilot_of

    # The episode the seed draws, fixed (a goal and a speed drawn per episode included), so
    # that the planner can fly it too.
    seed = trial.config.seed
    drawn = Simulator(trial.final_scenario, 1, 1)
    drawn.reset(seed=seed)
    scenario = drawn.episode_scenario(0)
    learned = fly_one(
        scenario, pilot_of(trial.final_policy(), True, scenario), seed, trial.test_fleet
    )
    flights = [("learned (greedy)", learned, scenario)]
    title = f"{Path(trial.out).name}: the final agent on the final task"
    try:
        planner = planned_pilot(scenario)
    except UserError:  # why is the planner's own message; the figure only says that it has none
        title += " (the planner has no flight for it)"
    else:
        flights.append(("planner's shortest", fly_one(scenario, planner, seed), scenario))
    return xz_panels(flights, output_path(path, ".png"), title=title)
