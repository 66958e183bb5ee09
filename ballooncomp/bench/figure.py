"""The figure of ``bench train``: each trial's mastery-test success against training steps."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ballooncomp.core.files import output_path


def success_figure(figures: Mapping[str, Any], path: str | Path) -> Path:
    """One panel per preset or peer: every trial's test success on the task it trains, after
    every iteration, against training steps; a dot where a trial reached the final task."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter

    thousands = FuncFormatter(lambda value, _: f"{value / 1000:g}k")

    names = list(figures["medians"])
    figure = Figure(figsize=(3.4 * len(names), 3.2), dpi=110, layout="constrained")
    axes_list = figure.subplots(1, len(names), sharey=True, squeeze=False)[0]
    last_task = max(row["tasks"] for row in figures["rows"])
    largest = max(
        (point["total_steps"] for row in figures["rows"] for point in row["curve"]), default=1
    )
    for axes, name in zip(axes_list, names, strict=True):
        rows = [row for row in figures["rows"] if row["preset"] == name]
        for number, row in enumerate(rows):
            steps = [point["total_steps"] for point in row["curve"]]
            success = [point["success"] for point in row["curve"]]
            colour = f"C{number % 10}"
            axes.plot(steps, success, lw=0.9, alpha=0.8, color=colour, label=f"seed {row['seed']}")
            final = [p for p in row["curve"] if p["task"] == last_task]
            if final:
                axes.plot(final[0]["total_steps"], final[0]["success"], "o", ms=3, color=colour)
        median = figures["medians"][name]
        axes.set(
            title=f"{name}: median {median['training_steps']:,.0f} steps\n"
            f"greedy {median['greedy_success']:.2f}, solved {median['solved']}/{len(rows)}",
            xlabel="training steps",
            xlim=(0, largest * 1.02),
            ylim=(-0.03, 1.03),
        )
        axes.xaxis.set_major_formatter(thousands)
        axes.grid(alpha=0.3)
    axes_list[0].set_ylabel("mastery test success, task in training")
    axes_list[0].legend(fontsize=7, loc="lower right")
    figure.suptitle(
        f"{figures['curriculum']}: each trial's mastery test against training steps\n"
        "(greedy or sampling, as its preset has it; a dot: the trial reached the final task)"
    )
    path = output_path(path, ".png")
    figure.savefig(path)
    return path
