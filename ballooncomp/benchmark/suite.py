"""Run a benchmark: every (task, algorithm, seed) trained and tested under the protocol, each
row written to ``benchmark.json`` as it ends, so that ``--resume`` continues an interrupted
benchmark where it stopped (a learner's trial resumes from its own saved state).

The folder: ``benchmark.json`` (the protocol, the code that made it, one row per task ×
condition × algorithm × seed), ``benchmark.md`` and ``benchmark.png``
(:mod:`~ballooncomp.benchmark.table`), ``scenarios/<task>-<condition>.json`` (the scenario a
task flies under a condition other than its reference, as every algorithm learns and is tested
on it), ``scenarios/<task>-<condition>-<part>.json`` (each component of a task,
:meth:`~ballooncomp.task.Task.components`, flown alone by what learned the whole) and
``runs/<task>[-<condition>]/<algorithm>-seed<k>/`` for what a learner keeps (ours: its run
directory).
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, ValidationError

from ballooncomp.benchmark import protocol
from ballooncomp.benchmark.algorithms import CannotFly, Trained, algorithm, can_fly_fleets
from ballooncomp.benchmark.table import write_table
from ballooncomp.core.errors import ConfigError, UserError, explain
from ballooncomp.core.files import atomic_write, link_out_of, read_text
from ballooncomp.core.parallel import as_finished, check_backend
from ballooncomp.core.schema import StrictModel
from ballooncomp.core.version import COMMIT_PATTERN, UNKNOWN, package_version, source_commit
from ballooncomp.envs.rollout import Fleet
from ballooncomp.scenario import Scenario, carry_wind_files, load_scenario
from ballooncomp.task import registry

FILE = "benchmark.json"
FORMAT_VERSION = 1
SCENARIOS = "scenarios"
#: bounds on what a shared benchmark.json may hold
MAX_ROWS = 100_000


class Row(StrictModel):
    """One task × algorithm × seed: trained, then tested."""

    task: str = Field(max_length=100)
    condition: str = Field(max_length=100)
    part: str | None = Field(
        None,
        max_length=100,
        description="the task's component flown alone (Task.components); None: the whole task",
    )
    algo: str = Field(max_length=100)
    seed: int = Field(ge=0, lt=2**32)
    training_steps: int = Field(ge=0, le=10**12)
    wall_seconds: float = Field(ge=0, le=10**9, allow_inf_nan=False)
    episodes: int = Field(ge=0, le=10**9)
    success: float = Field(ge=0, le=1, description="the share of test episodes that succeeded")
    mean_result: float | None = Field(
        allow_inf_nan=False, description="the mean result of those with one"
    )
    score: float = Field(
        ge=0, allow_inf_nan=False, description="the mean worth of the test episodes (protocol)"
    )
    normalised: float | None = Field(
        None, allow_inf_nan=False, description="0: random, 1: the condition's ceiling"
    )
    skipped: str | None = Field(
        None, max_length=1000, description="why the algorithm cannot fly the task (no test)"
    )
    commit: str = Field(UNKNOWN, pattern=COMMIT_PATTERN, description="the code that made it")


class Protocol(StrictModel):
    budget: int = Field(ge=1, le=10**12)
    episodes: int = Field(ge=1, le=10**9)


class Benchmark(StrictModel):
    format_version: Literal[1] = FORMAT_VERSION
    made_by: dict[str, str]
    protocol: Protocol
    rows: list[Row] = Field(max_length=MAX_ROWS)


@dataclass(frozen=True)
class Job:
    task: str
    condition: str
    algo: str
    seed: int
    budget: int
    episodes: int
    folder: str
    source: str  # the scenario learned and tested: task:<id>, or its condition's file
    #: the task's components (name, scenario file), each flown apart by what learned the whole
    parts: tuple[tuple[str, str], ...] = ()

    @property
    def key(self) -> tuple[str, str, str, int]:
        return (self.task, self.condition, self.algo, self.seed)

    @property
    def label(self) -> str:
        where = "" if self.condition == protocol.REFERENCE else f" · {self.condition}"
        return f"{self.task}{where} · {self.algo} · seed {self.seed}"


def row_key(row: dict[str, Any]) -> tuple[str, str, str, int]:
    return (row["task"], row["condition"], row["algo"], row["seed"])


def run_job(job: Job) -> list[dict[str, Any]]:
    """Train and test one row (in a worker process), then fly what learned the whole on each
    of the task's components: its rows, the whole's first. What learned nothing (a scripted
    pilot: no training steps) or cannot fly the whole (the planner, where the task is drawn
    per episode) is made for each component, as for a task of its own."""
    started = time.perf_counter()
    trained = _trained(job, job.source, Path(job.folder))
    rows = [_tested(job, None, job.source, trained, started)]
    for part, source in job.parts:
        started = time.perf_counter()
        flown = trained
        if isinstance(flown, str) or flown.training_steps == 0:
            flown = _trained(job, source, Path(job.folder) / part)
        rows.append(_tested(job, part, source, flown, started))
    return rows


def _trained(job: Job, source: str, folder: Path) -> Trained | str:
    """What ``job``'s algorithm learned on ``source``, among the condition's balloons; a
    string: why it cannot fly it."""
    learner = algorithm(job.algo)
    balloons = protocol.balloons(job.condition)
    if balloons == 1:  # the interface as every algorithm has it
        learn = partial(learner.train, source, job.budget, job.seed, folder)
    elif can_fly_fleets(learner):
        learn = partial(learner.train, source, job.budget, job.seed, folder, balloons=balloons)
    else:
        return (
            f"{job.algo} learns one balloon per world, not {balloons} together (an algorithm "
            "that can sets fleets = True and takes train(..., balloons=N))"
        )
    try:
        return learn()
    except CannotFly as error:  # e.g. the planner on a task that draws its episodes
        return str(error)


def _tested(
    job: Job, part: str | None, source: str, trained: Trained | str, started: float
) -> dict[str, Any]:
    """The row of ``trained``'s pilot flown on the test episodes of ``source`` (a string:
    why the algorithm cannot fly it)."""
    from ballooncomp.train.evaluate import test_flights
    from ballooncomp.train.runner import derive_seed

    common: dict[str, Any] = {
        "task": job.task,
        "condition": job.condition,
        "part": part,
        "algo": job.algo,
        "seed": job.seed,
        "commit": source_commit(),
    }
    if isinstance(trained, str):
        return Row(
            **common,
            training_steps=0,
            wall_seconds=round(time.perf_counter() - started, 3),
            episodes=0,
            success=0.0,
            mean_result=None,
            score=0.0,
            skipped=trained[:1000],
        ).model_dump()
    scenario = load_scenario(source)
    flights = test_flights(
        trained.pilot,
        scenario,
        episodes=job.episodes,
        envs=min(job.episodes, 25),
        seed=derive_seed(job.seed, "benchmark test"),
        fleet=Fleet(protocol.balloons(job.condition)),
    )
    values = protocol.episode_values(flights, scenario)
    results = [flight.result for flight in flights if flight.result is not None]
    return Row(
        **common,
        training_steps=trained.training_steps,
        wall_seconds=round(time.perf_counter() - started, 3),
        episodes=len(flights),
        success=float(np.mean([flight.success for flight in flights])) if flights else 0.0,
        mean_result=float(np.mean(results)) if results else None,
        score=float(values.mean()) if len(values) else 0.0,
    ).model_dump()


def plan(
    out: Path,
    tasks: Sequence[str],
    algos: Sequence[str],
    seeds: int,
    budget: int,
    episodes: int,
    conditions: Sequence[str] = (protocol.REFERENCE,),
) -> list[Job]:
    """Every row, the score's references (random, the condition's ceiling) included, cheap ones
    first per task and condition."""
    known = registry.task_ids()
    for task in tasks:
        if task not in known:
            raise UserError(f"--tasks: unknown task {task!r}; `ballooncomp tasks` lists them")
    for condition in conditions:
        if condition not in protocol.CONDITIONS:
            raise UserError(
                f"--conditions: unknown condition {condition!r}; use "
                f"{', '.join(protocol.CONDITIONS)}"
            )
    for name in dict.fromkeys([protocol.ZERO, *protocol.CEILING.values(), *algos]):
        algorithm(name)  # an unknown name is refused before anything runs
    jobs = []
    for task in tasks:
        for condition in conditions:
            ceiling = protocol.CEILING[condition]
            names = list(dict.fromkeys([protocol.ZERO, ceiling, *algos]))
            reference = condition == protocol.REFERENCE
            place = task if reference else f"{task}-{condition}"
            source = f"task:{task}" if reference else str(_scenario_path(out, task, condition))
            parts = tuple(
                (part, str(_scenario_path(out, task, condition, part)))
                for part in protocol.components(task)
            )
            for name in names:
                count = 1 if algorithm(name).seedless else seeds
                for seed in range(count):
                    folder = str(out / "runs" / place / f"{name}-seed{seed}")
                    jobs.append(
                        Job(task, condition, name, seed, budget, episodes, folder, source, parts)
                    )
    return jobs


def _scenario_path(out: Path, task: str, condition: str, part: str | None = None) -> Path:
    return out / SCENARIOS / f"{task}-{condition}{'' if part is None else '-' + part}.json"


def condition_scenarios(jobs: Sequence[Job]) -> dict[str, Scenario]:
    """The scenario files ``jobs`` fly, by path: each task under each condition other than its
    reference, and each component of a task under each condition; a task whose reference
    cannot fly a condition is a UserError naming both."""
    scenarios = {}
    for job in jobs:
        wanted = [] if job.condition == protocol.REFERENCE else [(None, job.source)]
        for part, source in [*wanted, *job.parts]:
            if source in scenarios:
                continue
            try:
                scenarios[source] = protocol.condition_scenario(job.task, job.condition, part)
            except ConfigError as error:
                raise UserError(
                    f"--conditions: task {job.task!r} cannot fly {job.condition!r}: "
                    f"{'; '.join(error.problems)}"
                ) from None
    return scenarios


def write_condition_scenarios(out: Path, scenarios: dict[str, Scenario]) -> None:
    """Write each scenario file (:func:`condition_scenarios`), with the wind files it reads
    carried beside it: what the rows learn and are tested on."""
    folder = out / SCENARIOS
    for path, scenario in scenarios.items():
        folder.mkdir(parents=True, exist_ok=True)
        data = carry_wind_files(scenario.to_dict(), folder)
        text = json.dumps(data, indent=1) + "\n"
        atomic_write(Path(path), text.encode())


def read_benchmark(path: Path) -> Benchmark:
    """A benchmark.json, validated; a damaged or foreign one is one clear UserError."""
    try:
        return Benchmark.model_validate(json.loads(read_text(path, "benchmark")))
    except json.JSONDecodeError as error:
        raise UserError(f"{path} is not valid JSON (line {error.lineno})") from None
    except ValidationError as error:
        raise UserError(
            f"{path} is not a benchmark: {'; '.join(explain(error, Benchmark, echo=False))}"
        ) from None


def with_normalised(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows with their normalised scores, from each task's random and ceiling rows under
    the same condition, on the same component (the mean of random's seeds; the ceiling is
    scripted: one)."""

    def flown(row: dict[str, Any]) -> tuple[str, str, str | None]:
        return row["task"], row["condition"], row.get("part")

    def mean_of(row: dict[str, Any], algo: str) -> float | None:
        scores = [
            r["score"]
            for r in rows
            if flown(r) == flown(row) and r["algo"] == algo and r.get("skipped") is None
        ]
        return float(np.mean(scores)) if scores else None

    out = []
    for row in rows:
        ceiling = protocol.CEILING.get(row["condition"], protocol.ONE)
        zero, one = mean_of(row, protocol.ZERO), mean_of(row, ceiling)
        score = None if row.get("skipped") else protocol.normalised(row["score"], zero, one)
        out.append({**row, "normalised": score})
    return out


Progress = Callable[[int, int, str], None]


def _replace(rows: list[dict[str, Any]], job: Job, job_rows: list[dict[str, Any]]) -> None:
    """``job``'s rows in ``rows``, in place of any it had (a whole written without its
    components)."""
    rows[:] = [row for row in rows if row_key(row) != job.key] + job_rows


def run_benchmark(
    out: Path,
    tasks: Sequence[str] | None = None,
    algos: Sequence[str] = ("ours",),
    seeds: int = 5,
    budget: int = protocol.BUDGET,
    episodes: int = protocol.TEST_EPISODES,
    jobs: int = 1,
    resume: bool = False,
    progress: Progress | None = None,
    conditions: Sequence[str] = (protocol.REFERENCE,),
    backend: str = "local",
    address: str | None = None,
) -> dict[str, Any]:
    """Run (or continue) a benchmark in ``out``; its benchmark.json as a dict.

    ``jobs`` rows run side by side: in a local process pool, or with ``backend="ray"`` as Ray
    tasks (on the cluster at ``address``, or a local Ray); the rows do not depend on where
    they ran."""
    check_backend(backend)
    say = progress or (lambda done, total, label: None)
    out = Path(out)
    if out.is_symlink():
        raise UserError(f"--out {out} is a link: give a plain folder")
    if out.is_dir() and (link := link_out_of(out)) is not None:  # a shared folder's trap
        raise UserError(f"{link} is a link out of {out}: remove it, or give another --out")
    path = out / FILE
    rows: list[dict[str, Any]] = []
    if path.exists() or path.is_symlink():
        if not resume:
            raise UserError(
                f"{out} already holds a benchmark: --resume continues it, or give another --out"
            )
        stored = read_benchmark(path)
        if stored.protocol != Protocol(budget=budget, episodes=episodes):
            raise UserError(
                f"{path} was run with budget {stored.protocol.budget} and "
                f"{stored.protocol.episodes} test episodes: resume it with the same --steps "
                "and --episodes"
            )
        rows = [row.model_dump() for row in stored.rows]
    planned = plan(out, tasks or registry.task_ids(), algos, seeds, budget, episodes, conditions)
    written: dict[tuple[str, str, str, int], set[str | None]] = {}
    for row in rows:
        written.setdefault(row_key(row), set()).add(row.get("part"))
    # a job is done when its whole and every component are (an older file may lack them)
    pending = [
        job
        for job in planned
        if not {None, *(part for part, _ in job.parts)} <= written.get(job.key, set())
    ]
    made_by = {"version": package_version(), "commit": source_commit()}
    header = {"made_by": made_by, "protocol": {"budget": budget, "episodes": episodes}}

    def save() -> dict[str, Any]:
        data = {"format_version": FORMAT_VERSION, **header, "rows": with_normalised(rows)}
        atomic_write(path, (json.dumps(data, indent=1) + "\n").encode())
        return data

    scenarios = condition_scenarios(planned)  # a task that cannot fly one: refused, nothing made
    out.mkdir(parents=True, exist_ok=True)
    write_condition_scenarios(out, scenarios)
    data = save()
    total, finished = len(planned), len(planned) - len(pending)
    say(finished, total, pending[0].label if pending else "done")
    if jobs <= 1 and backend == "local":  # in this process: nothing to start
        for job in pending:
            say(finished, total, job.label)
            _replace(rows, job, run_job(job))
            finished += 1
            data = save()
    else:
        results = as_finished(run_job, pending, jobs, backend, address)
        try:
            with contextlib.closing(results):  # an error here cancels the rows not started
                for index, job_rows in results:
                    _replace(rows, pending[index], job_rows)
                    finished += 1
                    say(finished, total, pending[index].label)
                    data = save()
        except BaseException:  # keep what ended; --resume runs the rest
            save()
            raise
    say(total, total, "done")
    write_table(out, data)
    return data
