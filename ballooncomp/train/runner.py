"""One trial: a curriculum of tasks trained with PPO, written to a run directory, resumable.

The trial is a small state machine. Each unit of work (one training iteration with its test,
one goal test, one round of candidate tests) ends by saving the whole state, so a trial killed at
any moment resumes from the last unit and, on the CPU, ends exactly as an uninterrupted one.

Phases: ``train`` (iterate on the current task until it is mastered or out of iterations; the
last with ``curriculum.until: budget``, until the trial's steps are used), then
``goal`` and ``sample`` for the adaptive curriculum (Algorithm 3), then ``final`` (test the
final agent) and ``done``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import torch
from pydantic import Field, ValidationError

from ballooncomp.core.errors import UserError, explain
from ballooncomp.core.files import MIN_FREE_BYTES, writable_folder
from ballooncomp.core.schema import StrictModel
from ballooncomp.core.version import package_version, source_commit
from ballooncomp.envs.conventions import generator_from
from ballooncomp.envs.rollout import ALONE, Fleet
from ballooncomp.envs.simulator import Simulator
from ballooncomp.scenario import Scenario, carry_wind_files, load_shared_scenario
from ballooncomp.scenario.overrides import changed_fields
from ballooncomp.train import curriculum as schedules
from ballooncomp.train import rundir
from ballooncomp.train.acting import Policy
from ballooncomp.train.config import TaskScenarios, TestConfig, TrainConfig, config_changes
from ballooncomp.train.evaluate import (
    Simulators,
    TestResult,
    load_policy,
    pilot_of,
    run_test,
    side_by_side,
)
from ballooncomp.train.explore import make_bonus
from ballooncomp.train.networks import load_agent, make_agent
from ballooncomp.train.ppo import PPO, Collector, collection_block, most_iteration_steps
from ballooncomp.train.summary import GoalTest, RunSummary, TaskSummary

Progress = Callable[[dict[str, Any]], None]


def _plain(value: Any) -> Any:
    """``value`` as JSON gives it back (tuples as lists), to compare with what a file held."""
    return json.loads(json.dumps(value))


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _listed(lines: list[str], most: int = 5) -> str:
    """The first ``most`` lines, joined, and how many more there are."""
    more = f"; and {len(lines) - most} more" if len(lines) > most else ""
    return "; ".join(lines[:most]) + more


#: the final test's results, as the saved state of a finished trial holds them
_FINAL = ("reward", "success", "greedy_reward", "greedy_success")


def derive_seed(seed: int, *keys: int | str) -> int:
    """A seed for one purpose of a trial (e.g. the test of task 3, iteration 7), reproducibly."""
    words = [
        seed,
        *(k if isinstance(k, int) else int.from_bytes(k.encode(), "little") % 2**32 for k in keys),
    ]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


def _better(result: TestResult, task: TaskRecord) -> bool:
    """Whether a test beats the task's best version: a higher success rate, or the same with a
    higher test reward (a result bettered after success is reached)."""
    if result.success != task.best_success:
        return result.success > task.best_success
    return task.best_reward is not None and result.reward > task.best_reward


@dataclass
class TaskRecord:
    """One task of the curriculum as trained: its parameter value and how it went."""

    number: int
    value: Any
    iterations: int = 0
    steps: int = 0
    best_success: float = -1.0  # below any success rate: no test yet
    best_iteration: int = 0
    best_reward: float | None = None  # the best version's test reward: it breaks ties of success
    last_success: float = 0.0
    mastered: bool = False


@dataclass
class TrialState:
    """Everything that changes during a trial, saved after every unit of work."""

    phase: str = "train"
    tasks: list[TaskRecord] = field(default_factory=list)
    total_steps: int = 0
    episodes: int = 0
    sampling_iteration: int = 1
    goal_tests: list[dict[str, Any]] = field(default_factory=list)
    final: dict[str, Any] = field(default_factory=dict)
    wall_seconds: float = 0.0
    offsets: dict[str, int] = field(default_factory=dict)
    rng: np.random.Generator | None = None
    collector: Collector | None = None
    collector_task: int = 0


class SavedState(StrictModel):
    """state.json: the plain part of a trial's saved state, validated on resume."""

    version: int = Field(ge=1, le=1)  # strict: ``true`` is no version (Literal[1] takes it)
    phase: Literal["train", "goal", "sample", "final", "done"]
    tasks: list[TaskSummary] = Field(min_length=1)
    total_steps: int = Field(ge=0)
    episodes: int = Field(ge=0)
    sampling_iteration: int = Field(ge=1)
    goal_tests: list[GoalTest]
    final: dict[str, float]
    wall_seconds: float = Field(ge=0)
    offsets: dict[Literal["train", "test"], Annotated[int, Field(ge=0)]]
    rng: dict[str, Any]
    collector_task: int = Field(ge=0)
    collector_rngs: list[dict[str, Any]] | None
    tensors: str


def _to_tensors(tree: Any) -> Any:
    """Numpy arrays (nested in dicts) as torch tensors, for a file torch loads weights-only."""
    if isinstance(tree, dict):
        return {key: _to_tensors(value) for key, value in tree.items()}
    return torch.from_numpy(np.array(tree))  # a copy (0-d arrays stay 0-d)


def _to_arrays(tree: Any) -> Any:
    if isinstance(tree, dict):
        return {key: _to_arrays(value) for key, value in tree.items()}
    if not isinstance(tree, torch.Tensor):
        raise ValueError(f"expected a tensor, found {type(tree).__name__}")
    return tree.numpy()


def check_device(device: str) -> None:
    """A clear error for a device this machine does not have or cannot train on: a tiny
    tensor is made there, given a gradient and copied back, as training will."""
    kind = torch.device(device).type  # the config allows only devices torch names
    if kind == "cuda" and not torch.cuda.is_available():
        raise UserError(
            f"device {device!r} requested, but this machine has no CUDA device; use cpu"
        )
    try:
        probe = torch.ones(2, device=device, requires_grad=True)
        (probe * 2).sum().backward()
        probe.grad.cpu().numpy()
    except Exception as error:  # torch says "not compiled with …", "could not run …" and more
        reason = " ".join(str(error).split())[:200]
        raise UserError(
            f"device {device!r} cannot train on this machine ({reason}); use cpu"
        ) from None


def _summary_writer() -> type:
    """TensorBoard's SummaryWriter, or a clear error without the optional extra."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        raise UserError(
            "--tensorboard needs the [tensorboard] extra: pip install -e '.[tensorboard]'"
        ) from None
    return SummaryWriter


class RunExistsError(UserError):
    """The output directory already holds a run."""


class Trial:
    """Train one trial of ``config`` into the run directory ``out``."""

    def __init__(
        self,
        config: TrainConfig,
        out: Path,
        progress: Progress | None = None,
        tensorboard: Path | None = None,
    ) -> None:
        self.config = config
        self.out = Path(out)
        self.progress = progress or (lambda _: None)
        self.tensorboard_dir = tensorboard
        # The scenarios as the configuration validated them (each once), and the simulators of
        # the tests, kept from test to test.
        self.final_scenario: Scenario = config.final_scenario
        self.scenario_for: TaskScenarios = config.task_scenarios
        self.simulators = Simulators()
        #: the fleet the agent is tested in: alone, or (observe_others) one like its training's
        self.test_fleet = Fleet(config.balloons, True) if config.observe_others else ALONE
        self.ppo_config = config.resolved_ppo()
        self.curriculum = config.curriculum
        self.adaptive = self.curriculum.schedule == "adaptive"
        self.values = [] if self.adaptive else schedules.schedule_values(self.curriculum)
        self.goal_value = self.curriculum.adaptive.goal if self.adaptive else self.values[-1]
        #: whether ``out`` holds a run to resume, once checked (:meth:`resuming` checks it)
        self._resumable: bool | None = None
        #: the policy of the agent being trained (once :meth:`run` has one)
        self.policy: Policy | None = None

    @classmethod
    def resuming(
        cls,
        out: Path,
        config: Path | None,
        overrides: dict[str, Any],
        tensorboard: Path | None = None,
    ) -> Trial:
        """The trial that resumes the run in ``out``: with the configuration file ``config``,
        or the run's own (read inside it) with ``overrides``, which must change nothing. The
        run is checked once, here, before its configuration is read."""
        from ballooncomp.train.config import load_train_config

        own = config is None
        resumable = rundir.resumable(Path(out), own_config=own)
        source = Path(out) / rundir.CONFIG if own else config
        loaded = load_train_config(source, within=Path(out) if own else None, **overrides)
        trial = cls(loaded, out, tensorboard=tensorboard)
        trial._resumable = resumable
        return trial

    def final_policy(self) -> Policy:
        """The final agent as a policy: the one in memory once the trial ran here, else (a run
        that had already ended when it was resumed) its last agent version, read from the run."""
        if self.policy is not None:
            return self.policy
        return load_policy(self.out)[0]

    def _fresh_state(self) -> TrialState:
        first = self.curriculum.adaptive.start if self.adaptive else self.values[0]
        return TrialState(
            tasks=[TaskRecord(1, first)], rng=np.random.default_rng([self.config.seed, 7])
        )

    # --------------------------------------------------------------- run
    def run(self, resume: bool = False) -> RunSummary:
        """Run (or resume) the trial; returns the summary also written to summary.json.

        Everything is checked before anything is written: what this machine lacks (a device,
        an extra), the output folder, and, resuming, that ``out`` holds this run and that its
        saved state is whole. A refused run leaves the file system as it was.
        """
        check_device(self.config.device)
        if self.tensorboard_dir is not None:
            _summary_writer()
            writable_folder(self.tensorboard_dir, "--tensorboard")
        if resume and self._resumable is None:
            self._resumable = rundir.resumable(self.out, own_config=False)
        if resume and self._resumable:
            self._require_same_config()
            if (self.out / rundir.SUMMARY).exists():
                summary = RunSummary.read(self.out / rundir.SUMMARY)
                if rundir.left_over(self.out):  # killed as it ended: its state, or its lock
                    with rundir.RunLock(self.out):
                        rundir.clear_state(self.out)
                return summary
        else:  # a new run, or one killed as it began (before run.json): from the start
            self._require_new_folder()
        with rundir.RunLock(self.out):
            threads = torch.get_num_threads()
            torch.set_num_threads(1)  # one core per trial: deterministic, trials side by side
            # Adam's moments of parameters whose gradient is zero (dead ReLU units) decay into
            # subnormal floats, which the CPU handles several times slower: flush them to zero.
            torch.set_flush_denormal(True)
            try:
                return self._run(resume)
            finally:
                torch.set_num_threads(threads)
                torch.set_flush_denormal(False)

    def _require_new_folder(self) -> None:
        """``out`` holds no run: nothing, other files, or a run killed as it began with this
        configuration (its config.yaml, no run.json); and none of a run's names is a link."""
        if self.out.exists() and not self.out.is_dir():
            raise RunExistsError(f"--out {self.out} is a file; give a folder for the run")
        if self.out.is_dir():
            rundir.require_plain(self.out)
        found = [
            name
            for name in (rundir.MARKER, rundir.CONFIG, rundir.SUMMARY, rundir.STATE)
            if (self.out / name).exists()
        ]
        if found == [rundir.CONFIG] and rundir.unstarted(self.out):
            changed = config_changes(
                rundir.read_mapping(self.out / rundir.CONFIG), self._as_run(copy=False)
            )
            if not changed:
                return writable_folder(self.out, "--out", free=MIN_FREE_BYTES)
            raise RunExistsError(
                f"{self.out} holds the {rundir.CONFIG} of a run stopped as it began, with other "
                f"settings ({_listed(changed)}); delete the folder or choose another --out"
            )
        if found:
            raise RunExistsError(
                f"{self.out} already holds a run ({found[0]}); pass --resume to continue it or "
                "choose another --out"
            )
        writable_folder(self.out, "--out", free=MIN_FREE_BYTES)

    def _as_run(self, copy: bool) -> dict[str, Any]:
        """The configuration as run, its wind files carried in the run (RUN/winds/; ``copy``:
        copied now, and flown from there) and named relative to it, so that the run reads the
        same wherever it is moved and reading it never leaves it."""
        data = self.config.as_run()
        scenario = data["scenario"]
        data["scenario"] = carry_wind_files(scenario, self.out, copy)
        if copy and data["scenario"] != scenario:  # its wind files: the run's copies from now on
            self.final_scenario = load_shared_scenario(data["scenario"], self.out)
            self.scenario_for = TaskScenarios(self.final_scenario, self.curriculum.parameter)
        return data

    def _require_same_config(self) -> None:
        """A resumed run must end as the uninterrupted one would, so its settings stay as they
        began: config.yaml as run.json recorded it (its digest), and this trial's the same."""
        recorded = rundir.recorded_config(self.out)  # None: a run made before it was recorded
        stored = rundir.read_run_config(self.out)
        if recorded is not None and rundir.config_digest(stored) != rundir.config_digest(recorded):
            edited = [
                f"{key}: the run began with {_short(old)}, config.yaml has {_short(new)}"
                for key, old, new in changed_fields(recorded, stored)
            ] or ["its values' types"]
            raise rundir.RunDirectoryError(
                f"{self.out / rundir.CONFIG} was changed since the run began ({_listed(edited)}); "
                "--resume continues a run as it was made: restore those values, or train a new "
                "run with another --out"
            )
        changed = config_changes(recorded or stored, self._as_run(copy=False))
        if changed:
            raise RunExistsError(
                f"{self.out} holds a run made with other settings ({_listed(changed)}); "
                "--resume continues a run as it was made: drop what differs or choose another --out"
            )

    def _run(self, resume: bool) -> RunSummary:
        self.bonus = make_bonus(self.config.exploration)  # one for the trial: counts carry on
        saved = resume and (self.out / rundir.STATE).exists()
        if saved:
            self._make_agent()
            state = self._restore()  # everything checked and in memory before a file changes
            self.train_log.truncate(state.offsets["train"])
            self.test_log.truncate(state.offsets["test"])
        else:  # a new run, or one killed before its first save: from the start
            rundir.begin(self.out, self._as_run(copy=True))
            self.train_log = rundir.JsonLines(self.out / rundir.TRAIN)
            self.test_log = rundir.JsonLines(self.out / rundir.TEST)
            self.train_log.truncate(0)
            self.test_log.truncate(0)
            rundir.kill_point("started")
            self._make_agent()
            state = self._fresh_state()
        self.state = state
        self.writer = self._tensorboard(state.total_steps)
        self.policy = self.agent.policy()
        started = time.perf_counter()
        try:
            while state.phase != "done":
                getattr(self, f"_{state.phase}")()
                state.wall_seconds += time.perf_counter() - started
                started = time.perf_counter()
                rundir.kill_point("unit")
                self._save()
        finally:
            if self.writer is not None:
                self.writer.close()
        summary = self._summary()
        rundir.write_json(self.out / rundir.SUMMARY, summary.to_json())
        rundir.kill_point("summary")
        rundir.clear_state(self.out)
        rundir.kill_point("cleared")
        return summary

    def _make_agent(self) -> None:
        """The agent and its learner. Its sizes are those of the simulator that tests it on the
        goal task at the end (kept until then), built from the scenarios the run flies (in a
        new run that carries wind files, the run's copies)."""
        ppo, protocol = self.ppo_config, TestConfig()
        sizes = self.simulators(
            self.scenario_for.judged(self.goal_value),  # as the final test flies it
            side_by_side(protocol.envs, protocol.steps, protocol.episodes),
            keep=True,
            fleet=self.test_fleet,
        )
        torch.manual_seed(self.config.seed)
        self.agent = make_agent(
            ppo.network,
            sizes.observation_size,
            sizes.actions.nvec,
            ppo.network_settings(),
            ppo.orthogonal_init,
        )
        if ppo.task_action_prior is not None:
            self.agent.prefer_nothing(ppo.task_action_prior)
        self.learner = PPO(self.agent, self.ppo_config, self.config.device)

    def _restore(self) -> TrialState:
        """The saved state, validated whole: a damaged, foreign or mismatched part is a
        RunDirectoryError naming it, raised before anything on disk changes."""
        plain, tensors = rundir.load_state(self.out)
        where = self.out / rundir.STATE
        try:
            saved = SavedState.model_validate(plain)
        except ValidationError as error:
            raise rundir.RunDirectoryError(
                f"{where} is not a saved state of this version: {'; '.join(explain(error, SavedState))}"
            ) from None
        self.train_log = rundir.JsonLines(self.out / rundir.TRAIN)
        self.test_log = rundir.JsonLines(self.out / rundir.TEST)
        self.train_log.check(saved.offsets["train"])
        self.test_log.check(saved.offsets["test"])
        problem = self._inconsistency(saved)
        if problem:
            raise rundir.RunDirectoryError(
                f"{where} does not fit this run: {problem}; the run directory is damaged or "
                "belongs to another run"
            )
        state = TrialState(
            phase=saved.phase,
            tasks=[TaskRecord(**task.model_dump()) for task in saved.tasks],
            total_steps=saved.total_steps,
            episodes=saved.episodes,
            sampling_iteration=saved.sampling_iteration,
            goal_tests=[test.model_dump() for test in saved.goal_tests],
            final=dict(saved.final),
            wall_seconds=saved.wall_seconds,
            offsets=dict(saved.offsets),
            collector_task=saved.collector_task,
        )
        try:
            state.rng = generator_from(saved.rng)
            if not isinstance(tensors, dict):
                raise ValueError("its tensor file holds no mapping")
            self.agent.load_state_dict(tensors["agent"])
            self.learner.load_optimizer(tensors["optimizer"])
            torch.set_rng_state(tensors["torch_rng"])
            if self.bonus is not None:
                self.bonus.restore(_to_arrays(tensors["exploration"]))
            if saved.collector_rngs is not None:
                task = state.tasks[-1]
                state.collector = self._collector(task)
                state.collector.restore(_to_arrays(tensors["collector"]), saved.collector_rngs)
        except (KeyError, ValueError, RuntimeError, TypeError) as error:
            reason = " ".join(str(error).split())[:200]
            raise rundir.RunDirectoryError(
                f"{where} and {saved.tensors} do not fit this run ({reason}); the run directory is "
                "damaged or belongs to another run"
            ) from None
        return state

    def _inconsistency(self, saved: SavedState) -> str | None:
        """What in a saved state cannot come from this run, its configuration and its logs
        (None if nothing): its counters are bounded by them, never trusted as they are."""
        problem = self._tasks_problem(saved) or self._progress_problem(saved)
        if problem:
            return problem
        episodes = self.train_log.rows(saved.offsets["train"])
        self.test_log.rows(saved.offsets["test"])  # (its lines whole)
        if saved.episodes != episodes:
            return f"episodes {saved.episodes} is not the {episodes} lines {rundir.TRAIN} holds"
        return None

    def _tasks_problem(self, saved: SavedState) -> str | None:
        """The tasks: the curriculum's, within its iterations and their steps."""
        tasks = saved.tasks
        if [task.number for task in tasks] != list(range(1, len(tasks) + 1)):
            return "its tasks are not numbered 1, 2, 3 ..."
        if not self.adaptive and _plain([t.value for t in tasks]) != _plain(
            self.values[: len(tasks)]
        ):
            return "its tasks are not the curriculum's"
        for task in tasks:
            # trained on until the budget: as many iterations as steps at most
            most, name = (
                (self.curriculum.total_steps, "total_steps")
                if self._trains_on(task)
                else (self.curriculum.max_iterations, "max_iterations")
            )
            if task.iterations > most:
                return f"task {task.number} has {task.iterations} iterations, more than {name}"
            if task.steps > task.iterations * most_iteration_steps(
                self.ppo_config, self.config.balloons, self._block
            ):
                return f"task {task.number} has more steps than its iterations collect"
            if task.best_iteration > task.iterations:
                return f"task {task.number} has its best iteration after its last"
        if saved.total_steps != sum(task.steps for task in tasks):
            return f"total_steps {saved.total_steps} is not the sum of its tasks' steps"
        return None

    def _progress_problem(self, saved: SavedState) -> str | None:
        """The phase: where the tasks, goal tests and final test say the trial is."""
        tasks, phase = saved.tasks, saved.phase
        if not all(self._finished(task) for task in tasks[:-1]):
            return "a task before the last one is unfinished"
        budget = self.curriculum.total_steps
        spent = budget is not None and saved.total_steps >= budget  # it ended the training
        if phase != "train" and spent:
            pass  # the trial's budget ended its last task's training, finished or not
        elif self._finished(tasks[-1]) == (phase == "train"):  # training ends with its last task
            return f"phase {phase!r} with its last task {'' if phase == 'train' else 'un'}finished"
        if not self.adaptive:
            if phase in ("goal", "sample") or saved.goal_tests or saved.sampling_iteration != 1:
                return "a fixed curriculum has no goal tests nor sampling iterations"
        else:  # a goal test ends each sampling iteration; the next one's task is trained on
            tested = saved.sampling_iteration - (phase in ("train", "goal"))
            if (
                saved.sampling_iteration > self.curriculum.adaptive.sampling_iterations
                or len(tasks) != saved.sampling_iteration
                or [test.sampling_iteration for test in saved.goal_tests]
                != list(range(1, tested + 1))
            ):
                return "its sampling iterations, tasks and goal tests do not agree"
        if (phase == "done") != (set(saved.final) == set(_FINAL)):
            return "its final test does not fit its phase"
        if saved.collector_task > len(tasks):
            return f"collector_task {saved.collector_task} is no task of it"
        return None

    def _trains_on(self, task: TaskSummary | TaskRecord) -> bool:
        """Whether ``task`` is the last one and the curriculum trains it ``until`` the trial's
        budget (its own mastery, iterations and steps do not end it)."""
        return (
            self.curriculum.until == "budget"
            and not self.adaptive
            and task.number == len(self.values)
        )

    def _finished(self, task: TaskSummary | TaskRecord) -> bool:
        """Whether training on ``task`` is over: mastered, or out of iterations or steps (the
        last task trained on until the budget: never, the budget ends the trial)."""
        if self._trains_on(task):
            return False
        budget = self.curriculum.max_steps
        return (
            task.mastered
            or task.iterations >= self.curriculum.max_iterations
            or (budget is not None and task.steps >= budget)
        )

    def _save(self) -> None:
        state = self.state
        state.offsets = {"train": self.train_log.size(), "test": self.test_log.size()}
        collector_arrays, collector_rngs = (
            state.collector.state() if state.collector is not None else (None, None)
        )
        plain = {
            "version": 1,
            "phase": state.phase,
            "tasks": [asdict(task) for task in state.tasks],
            "total_steps": state.total_steps,
            "episodes": state.episodes,
            "sampling_iteration": state.sampling_iteration,
            "goal_tests": state.goal_tests,
            "final": state.final,
            "wall_seconds": state.wall_seconds,
            "offsets": state.offsets,
            "rng": state.rng.bit_generator.state,
            "collector_task": state.collector_task,
            "collector_rngs": collector_rngs,
        }
        tensors = {
            "agent": self.agent.weights(),
            "optimizer": self.learner.optimizer.state_dict(),
            "torch_rng": torch.get_rng_state(),
            "collector": None if collector_arrays is None else _to_tensors(collector_arrays),
            "exploration": None if self.bonus is None else torch.from_numpy(self.bonus.state()),
        }
        if self.writer is not None:
            self.writer.flush()  # what the saved state has logged is on disk before it commits
        rundir.save_state(self.out, plain, tensors)

    def _tensorboard(self, step: int):
        if self.tensorboard_dir is None:
            return None
        writer = _summary_writer()
        # purge_step drops events logged after the last saved state of an interrupted run: the
        # saved state's own (at its step) are flushed and stay, anything later is replayed.
        return writer(str(self.tensorboard_dir), purge_step=step + 1 if step else None)

    def _scalars(self, values: dict[str, float]) -> None:
        if self.writer is not None:
            for key, value in values.items():
                self.writer.add_scalar(key, value, self.state.total_steps)

    # ------------------------------------------------------------ phases
    def _test(
        self, value: Any, kind: str, *keys: int, greedy: bool | None = None, protocol: bool = False
    ) -> TestResult:
        """Test the current policy on a task; ``protocol``: the paper's test (5000 steps) rather
        than the configured one (which may be shorter, e.g. one greedy episode)."""
        test = TestConfig() if protocol else self.curriculum.test
        greedy = test.greedy if greedy is None else greedy
        scenario = self.scenario_for.judged(value)
        seed = derive_seed(self.config.seed, kind, *keys)
        result = run_test(
            pilot_of(self.policy, greedy, scenario),
            scenario,
            steps=test.steps,
            envs=test.envs,
            seed=seed,
            episodes=test.episodes,
            simulators=self.simulators,
            fleet=self.test_fleet,
        )
        task = self.state.tasks[-1]
        self.test_log.append(
            [
                {
                    "trial": self.config.trial,
                    "kind": kind,
                    "task": task.number,
                    "iteration": task.iterations,
                    "value": value,
                    "greedy": greedy,
                    "total_steps": self.state.total_steps,
                    **result.to_dict(),
                }
            ]
        )
        return result

    def _train(self) -> None:
        state, task, ppo = self.state, self.state.tasks[-1], self.ppo_config
        if state.collector is None or state.collector_task != task.number:
            state.collector = self._collector(task)
            state.collector_task = task.number
        samples = state.collector.collect(self.policy, ppo.steps_per_iteration, state.rng)
        losses = self.learner.update(samples, state.rng)
        self.policy = self.agent.policy()
        steps = int(samples.valid.sum())  # real transitions (a waiting balloon's are not)
        task.iterations += 1
        task.steps += steps
        state.total_steps += steps
        rows = []
        start = state.total_steps - steps
        # real transitions collected by the end of each row (a waiting balloon's are none)
        so_far = np.cumsum(samples.valid.sum(axis=1))
        for reward, length, row, success in samples.episodes:
            state.episodes += 1
            rows.append(
                {
                    "trial": self.config.trial,
                    "task": task.number,
                    "iteration": task.iterations,
                    "episode": state.episodes,
                    "reward": reward,
                    "success": success,
                    "steps": length,
                    # Training steps when the episode ended (every environment's, so far).
                    "total_steps": start + int(so_far[row]),
                }
            )
        self.train_log.append(rows)
        result = self._test(task.value, "task", task.number, task.iterations)
        task.last_success = result.success
        if _better(result, task):
            task.best_success, task.best_iteration = result.success, task.iterations
            task.best_reward = result.reward
            self._checkpoint(task, result)
        episodes = samples.episodes
        mean_reward = float(np.mean([e[0] for e in episodes])) if episodes else 0.0
        mean_success = float(np.mean([e[3] for e in episodes])) if episodes else 0.0
        self._scalars(
            {
                "train/episode_reward": mean_reward,
                "train/success": mean_success,
                "train/episodes": len(episodes),
                **{f"train/{k}": v for k, v in losses.items()},
                "test/success": result.success,
                "test/reward": result.reward,
                "test/mean_length": result.mean_length,
                "curriculum/task": task.number,
                "curriculum/value": float(np.mean(task.value)),
            }
        )
        self.progress(
            {
                "phase": "train",
                "task": task.number,
                "tasks": None if self.adaptive else len(self.values),
                "value": task.value,
                "iteration": task.iterations,
                "test_success": result.success,
                "total_steps": state.total_steps,
            }
        )
        task.mastered = result.success >= self.curriculum.threshold
        budget = self.curriculum.total_steps
        if budget is not None and state.total_steps >= budget:  # the trial's steps are used
            state.phase = "final"
            return
        if not self._finished(task):
            return
        if self.adaptive:
            state.phase = "goal"
        elif task.number < len(self.values):
            state.tasks.append(TaskRecord(task.number + 1, self.values[task.number]))
        else:
            state.phase = "final"

    def _collector(self, task: TaskRecord) -> Collector:
        """The collector of ``task``: ``num_envs`` environments × ``balloons`` balloons."""
        simulator = Simulator(
            self.scenario_for(task.value),
            self.ppo_config.num_envs,
            self.config.balloons,
            others=self.config.observe_others,
        )
        return Collector(
            simulator,
            derive_seed(self.config.seed, "train", task.number),
            self.bonus,
            self.agent.memory_size,
            self._block,
        )

    @property
    def _block(self) -> int:
        """The rows each iteration's collection comes in (:func:`collection_block`)."""
        return collection_block(self.ppo_config, self.config.balloons, self.agent.memory_size > 0)

    def _checkpoint(self, task: TaskRecord, result: TestResult) -> None:
        rundir.save_checkpoint(
            rundir.checkpoint_path(self.out, task.number),
            {
                "weights": self.agent.weights(),
                "agent": self.agent.spec(),
                "task": task.number,
                "value": task.value,
                "iteration": task.iterations,
                "test_success": result.success,
                "scenario": carry_wind_files(self.scenario_for(task.value).to_dict(), self.out),
                # the other balloons it observes: it flies in worlds of that many more
                "others": self.test_fleet.balloons - 1 if self.test_fleet.others else 0,
            },
        )

    def _goal(self) -> None:
        """Adaptive: test on the goal task after training; stop or sample the next task."""
        state, task = self.state, self.state.tasks[-1]
        # The paper's test size, with the policy (greedy or sampling) that judges mastery.
        result = self._test(
            self.goal_value,
            "goal",
            state.sampling_iteration,
            greedy=self.curriculum.test.greedy,
            protocol=True,
        )
        state.goal_tests.append(
            {
                "sampling_iteration": state.sampling_iteration,
                "value": task.value,
                "success": result.success,
                "reward": result.reward,
            }
        )
        self._scalars({"curriculum/goal_success": result.success})
        self.progress(
            {
                "phase": "goal",
                "task": task.number,
                "tasks": None,
                "value": task.value,
                "iteration": task.iterations,
                "test_success": result.success,
                "total_steps": state.total_steps,
            }
        )
        at_goal = schedules.near_goal(task.value, self.goal_value, 1.0)
        if (
            result.success >= self.curriculum.threshold
            or at_goal
            or state.sampling_iteration >= self.curriculum.adaptive.sampling_iterations
        ):
            state.phase = "final"
        else:
            state.phase = "sample"

    def _sample(self) -> None:
        """Adaptive: draw candidate tasks, test each, and train next on the chosen one."""
        state, settings = self.state, self.curriculum.adaptive
        state.sampling_iteration += 1
        current = state.tasks[-1].value
        candidates = schedules.draw_candidates(settings, current, state.rng)
        rewards = [
            self._test(c, "sample", state.sampling_iteration, i, protocol=True).success
            for i, c in enumerate(candidates)
        ]
        chosen = candidates[schedules.choose_candidate(candidates, rewards, settings)]
        state.tasks.append(TaskRecord(len(state.tasks) + 1, chosen))
        state.phase = "train"

    def _final(self) -> None:
        """Test the final agent: the best model of the last task (fixed curricula), or the agent
        after the last training (adaptive), stochastically and greedily."""
        state, task = self.state, self.state.tasks[-1]
        if not self.adaptive:
            path = rundir.checkpoint_path(self.out, task.number)
            best = load_agent(rundir.load_checkpoint(path), path)  # checked
            if best.spec() != self.agent.spec():
                raise rundir.RunDirectoryError(
                    f"{path} holds another agent than this run trains (the run is damaged)"
                )
            self.agent.load_state_dict(best.state_dict())
            self.policy = self.agent.policy()
        goal = self.goal_value
        stochastic = self._test(goal, "final", 0, greedy=False, protocol=True)
        greedy = self._test(goal, "final", 1, greedy=True, protocol=True)
        state.final = {
            "reward": stochastic.reward,
            "success": stochastic.success,
            "greedy_reward": greedy.reward,
            "greedy_success": greedy.success,
        }
        state.phase = "done"

    # ----------------------------------------------------------- summary
    def _summary(self) -> RunSummary:
        state, final = self.state, self.state.final
        reward, success = final["reward"], final["success"]
        greedy = self.curriculum.test.greedy
        if self.adaptive and state.goal_tests and not greedy:
            # As the paper reports it: the goal-task test after the last sampling iteration;
            # the fresh retest of the same agent stays in the summary beside it.
            reward, success = state.goal_tests[-1]["reward"], state.goal_tests[-1]["success"]
        # Solved by the policy that judged mastery: sampling (the paper's) or greedy.
        judged = final["greedy_success"] if greedy else success
        return RunSummary(
            trial=self.config.trial,
            seed=self.config.seed,
            preset=self.config.preset,
            curriculum=self.curriculum.schedule,
            parameter=self.curriculum.parameter,
            training_steps=state.total_steps,
            tasks=len(state.tasks),
            episodes=state.episodes,
            final_test_reward=reward,
            final_success=success,
            final_retest_reward=final["reward"],
            final_greedy_success=final["greedy_success"],
            final_greedy_reward=final["greedy_reward"],
            solved=judged >= self.curriculum.threshold,
            wall_seconds=round(state.wall_seconds, 3),
            finished_at=time.time(),  # when the trial ended (reproductions time presets by it)
            task_list=[TaskSummary(**asdict(task)) for task in state.tasks],
            goal_tests=[GoalTest(**entry) for entry in state.goal_tests],
            version=package_version(),
            commit=source_commit(),
        )
