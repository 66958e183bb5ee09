"""A benchmark's table (benchmark.md) and figure (benchmark.png), from its benchmark.json."""

from __future__ import annotations

import io
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ballooncomp.benchmark import protocol
from ballooncomp.core.files import atomic_write

TABLE, FIGURE = "benchmark.md", "benchmark.png"


def entry(row: dict[str, Any]) -> str:
    """A row's line of the table: its task, under a condition other than the reference, and
    the component flown alone (``mixture [jdg]``)."""
    condition = row.get("condition", protocol.REFERENCE)
    name = row["task"] if condition == protocol.REFERENCE else f"{row['task']} · {condition}"
    return name if row.get("part") is None else f"{name} [{row['part']}]"


def _wholes(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The table's lines of whole tasks (not components): what the mean over tasks averages."""
    return list(dict.fromkeys(entry(row) for row in rows if row.get("part") is None))


def _algos(rows: Sequence[dict[str, Any]]) -> list[str]:
    return list(dict.fromkeys(row["algo"] for row in rows))


def _cells(rows: Sequence[dict[str, Any]], task: str, algo: str, key: str) -> list[float]:
    return [
        row[key]
        for row in rows
        if entry(row) == task and row["algo"] == algo and row[key] is not None
    ]


def _skipped(rows: Sequence[dict[str, Any]], task: str, algo: str) -> bool:
    mine = [row for row in rows if entry(row) == task and row["algo"] == algo]
    return bool(mine) and all(row.get("skipped") for row in mine)


def median_normalised(rows: Sequence[dict[str, Any]], task: str, algo: str) -> float | None:
    values = _cells(rows, task, algo, "normalised")
    return statistics.median(values) if values else None


def _number(value: float) -> str:
    text = f"{value:.2f}"
    return "0.00" if text == "-0.00" else text


def _spread(values: list[float]) -> str:
    if not values:
        return "—"
    middle = _number(statistics.median(values))
    if len(values) == 1:
        return middle
    return f"{middle} ({_number(min(values))}–{_number(max(values))})"


def _skip_notes(rows: Sequence[dict[str, Any]]) -> list[str]:
    notes = {(entry(row), row["algo"]): row["skipped"] for row in rows if row.get("skipped")}
    if not notes:
        return []
    lines = ["Skipped (the algorithm cannot fly the task):", ""]
    lines += [f"- {task} · {algo}: {why}" for (task, algo), why in notes.items()]
    return [*lines, ""]


def table_markdown(data: dict[str, Any]) -> str:
    rows = data["rows"]
    algos = _algos(rows)
    tasks = list(dict.fromkeys(entry(row) for row in rows))
    made = data["made_by"]
    commits = sorted({row.get("commit", "unknown") for row in rows} or {made["commit"]})
    budget, episodes = data["protocol"]["budget"], data["protocol"]["episodes"]
    lines = [
        "# Benchmark",
        "",
        f"Made by commit {', '.join(commits)} (ballooncomp {made['version']}). Each task's "
        "reference scenario (`task · condition`: under that condition; `task [part]`: "
        "what learned the whole task flown on that part of it alone); a budget of "
        f"{budget:,} training steps per task and seed; {episodes} test episodes per row. "
        "Normalised score: 0 is the random pilot, 1 the ceiling — the planner, the oracle "
        "under `forecast` (docs/benchmark.md); the median over seeds (min–max); — where "
        "undefined (the ceiling no better than random, or not run).",
        "",
        "| task | " + " | ".join(algos) + " |",
        "| --- |" + " --- |" * len(algos),
    ]
    for task in tasks:
        cells = [
            "skipped"
            if _skipped(rows, task, algo)
            else _spread(_cells(rows, task, algo, "normalised"))
            for algo in algos
        ]
        lines.append(f"| {task} | " + " | ".join(cells) + " |")
    means = []
    for algo in algos:
        medians = [median_normalised(rows, task, algo) for task in _wholes(rows)]
        known = [m for m in medians if m is not None]
        means.append(f"{_number(statistics.mean(known))} ({len(known)} tasks)" if known else "—")
    lines += ["| **mean over tasks** | " + " | ".join(means) + " |", ""]
    lines += _skip_notes(rows)
    lines += [
        "Success rate and mean result (the task's own units), mean over seeds:",
        "",
        "| task | " + " | ".join(algos) + " |",
        "| --- |" + " --- |" * len(algos),
    ]
    for task in tasks:
        cells = []
        for algo in algos:
            success = _cells(rows, task, algo, "success")
            results = _cells(rows, task, algo, "mean_result")
            if _skipped(rows, task, algo):
                cells.append("skipped")
                continue
            if not success:
                cells.append("—")
                continue
            result = f"{statistics.mean(results):.3g}" if results else "none"
            cells.append(f"{statistics.mean(success):.2f} / {result}")
        lines.append(f"| {task} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_figure(path: Path, data: dict[str, Any]) -> None:
    """Per task, each algorithm's median normalised score as a bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = data["rows"]
    # the ceiling's bars are 1 where it is the ceiling; the planner flies open loop under
    # forecast, where it is a pilot like the others
    tasks = list(dict.fromkeys(entry(row) for row in rows))
    algos = drawn_algos(rows, tasks)
    height_in = max(2.5, 1.0 + 0.35 * len(tasks) * max(len(algos), 1) ** 0.5)
    figure, axes = plt.subplots(figsize=(9.5, height_in))
    height = 0.8 / max(len(algos), 1)
    for number, algo in enumerate(algos):
        values = [median_normalised(rows, task, algo) for task in tasks]
        bars = [float("nan") if v is None else v for v in values]
        positions = [t + number * height for t in range(len(tasks))]
        axes.barh(positions, bars, height=height, label=algo)
    axes.set_yticks([t + 0.4 - height / 2 for t in range(len(tasks))], tasks)
    axes.invert_yaxis()
    for x, label in ((0.0, "random"), (1.0, "ceiling")):
        axes.axvline(x, color="grey", linewidth=0.8, linestyle="--")
        axes.text(x, -0.7, label, ha="center", fontsize=8, color="grey")
    axes.set_xlabel("normalised score (median over seeds)")
    if algos:
        # beside the bars, not over them: a row's bars reach either edge
        axes.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    figure.tight_layout()
    image = io.BytesIO()
    figure.savefig(image, format="png", dpi=100)
    plt.close(figure)
    atomic_write(path, image.getvalue())  # never through a link planted in the folder


def drawn_algos(rows: Sequence[dict[str, Any]], tasks: Sequence[str]) -> list[str]:
    """The algorithms the figure draws: all but random (the 0 of every bar), and but those
    with no score anywhere (every row skipped): they have no bar to draw."""
    return [
        algo
        for algo in _algos(rows)
        if algo != protocol.ZERO
        and any(median_normalised(rows, t, algo) is not None for t in tasks)
    ]


def write_table(out: Path, data: dict[str, Any]) -> None:
    atomic_write(out / TABLE, table_markdown(data).encode())
    write_figure(out / FIGURE, data)
