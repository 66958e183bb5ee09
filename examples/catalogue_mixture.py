"""One agent for the whole catalogue: every task that mixes, drawn per episode, learned
by one policy and scored on each task alone beside the planner and the random pilot.

    python examples/catalogue_mixture.py --out runs/catalogue            # ours, 5 seeds
    python examples/catalogue_mixture.py --out runs/catalogue --resume   # continue it

It registers a task ``catalogue`` from here, as a plug-in registers its own: a mixture of every
registered task (an installed plug-in's too; all but the sequence and the mixture, which cannot
be one of several) on their reference scenarios' task fields. Then it runs ``ballooncomp
benchmark`` on it, which flies what learned the whole on each task alone (the mixture's
components) and normalises it against random and the planner there. docs/benchmark.md has the
measured table.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ballooncomp.benchmark import protocol
from ballooncomp.benchmark.suite import run_benchmark
from ballooncomp.task import registry
from ballooncomp.tasks.mixture import TaskMixture

#: tasks that cannot be one of a mixture's tasks
NOT_MIXED = ("mixture", "sequence")
TASK_ID = "catalogue"


def mixed_tasks() -> list[str]:
    """The tasks the catalogue mixes: every registered one (an installed plug-in's too) that
    can be one of a mixture's."""
    return [t for t in registry.task_ids() if t not in (*NOT_MIXED, TASK_ID)]


def reference_fields(task_id: str) -> dict[str, Any]:
    """The task fields of a task's reference scenario, as one task of a mixture (a reference's
    wind, launch and length are the mixture's own, the paper's)."""
    params = protocol.reference_scenario(task_id).task.params.model_dump(exclude_none=True)
    return {
        "id": task_id,
        **{k: v for k, v in params.items() if k not in ("reward", "result_scale")},
    }


class Catalogue(TaskMixture):
    """Every registered task that mixes, drawn per episode."""

    name = "Every task"

    @classmethod
    def reference(cls) -> dict[str, Any]:
        return {"task": {"tasks": [reference_fields(t) for t in mixed_tasks()]}}


def register() -> None:
    if TASK_ID not in registry.task_ids():
        registry.register_task(TASK_ID, Catalogue, source="examples/catalogue_mixture.py")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="the benchmark folder")
    parser.add_argument("--seeds", type=int, default=5, help="seeds of ours and random")
    parser.add_argument("--steps", type=int, default=protocol.BUDGET, help="training budget")
    parser.add_argument("--jobs", type=int, default=2, help="rows side by side")
    parser.add_argument("--resume", action="store_true", help="continue the folder's benchmark")
    options = parser.parse_args()
    register()
    run_benchmark(
        options.out,
        tasks=[TASK_ID],
        algos=("ours", "hover", "climb-then-descend"),
        seeds=options.seeds,
        budget=options.steps,
        jobs=options.jobs,
        resume=options.resume,
        progress=lambda done, total, label: print(f"{done}/{total} {label}", flush=True),
    )
    print(f"the table: {options.out / 'benchmark.md'}")


if __name__ == "__main__":
    main()
