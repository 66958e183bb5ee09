"""The flight figure draws its static parts once and only what moves after (fast frames)."""

from __future__ import annotations

import numpy as np

from ballooncomp.envs.render import TRAJECTORY, figure_of
from ballooncomp.envs.simulator import Simulator
from ballooncomp.scenario import load_scenario

RED = np.array([0xD6, 0x27, 0x28])  # tab:red, the trajectory's colour


def red_pixels(frame: np.ndarray) -> int:
    return int((np.abs(frame.astype(int) - RED).sum(axis=-1) < 40).sum())


def counted(figure):
    """Count the full draws of the figure's canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(figure.figure)
    calls = []
    original = canvas.draw
    canvas.draw = lambda: (calls.append(1), original())[1]
    return calls


def test_frames_redraw_only_the_trajectory_until_the_wind_changes():
    assert TRAJECTORY == "tab:red"  # tab:red is #d62728
    sim = Simulator(load_scenario("paper"))
    figure = figure_of(sim)
    draws = counted(figure)
    path = np.array([[0.5, 0.5, 0.0], [0.5, 0.5, 0.1], [0.45, 0.5, 0.2], [0.4, 0.5, 0.3]])
    winds = sim.world.station_winds()[0]
    frames = [figure.draw([path[: k + 1]], winds=winds) for k in range(len(path))]
    assert len(draws) == 1  # the background once, the trajectory blitted over it
    assert red_pixels(frames[-1]) > red_pixels(frames[1]) > 0  # the line grows
    assert not np.array_equal(frames[1], frames[-1])
    # the background restored: a shorter path again gives the same pixels as before
    np.testing.assert_array_equal(figure.draw([path[:2]], winds=winds), frames[1])
    figure.draw([path], winds=winds * 0.5)  # a new wind: the background is drawn again
    assert len(draws) == 2
    figure.draw([path, path * 0.9], labels=["a", "b"], winds=winds * 0.5)  # new artists
    assert len(draws) == 3


def test_a_saved_figure_draws_the_trajectories(tmp_path):
    import matplotlib.image

    figure = figure_of(Simulator(load_scenario("paper")))
    path = np.array([[0.5, 0.5, 0.0], [0.5, 0.5, 0.5], [0.2, 0.5, 0.5]])
    figure.draw([path])
    figure.save(str(tmp_path / "f.png"))
    image = (matplotlib.image.imread(tmp_path / "f.png")[..., :3] * 255).astype(int)
    assert red_pixels(image) > 100
