"""The run summary: what a finished trial wrote to summary.json, typed and validated on read.

The runner writes it; the CLI, the benchmarks and the report read it through
:meth:`RunSummary.read`, never as a bare dict.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationError

from ballooncomp.core.errors import ConfigError, UserError, explain
from ballooncomp.core.files import read_text
from ballooncomp.core.schema import StrictModel
from ballooncomp.core.version import COMMIT_PATTERN, UNKNOWN, VERSION_PATTERN
from ballooncomp.train.rundir import require_not_link

SUMMARY_VERSION = 1


class TaskSummary(StrictModel):
    """One task of the curriculum as trained."""

    number: int = Field(ge=1, description="the task's place in the curriculum, from 1")
    value: Any = Field(description="the curriculum parameter's value on this task")
    iterations: int = Field(ge=0, description="training iterations on it")
    steps: int = Field(ge=0, description="training steps on it")
    best_success: float = Field(
        ge=-1, le=1, description="the best test success rate (its agent version); -1: no test yet"
    )
    best_iteration: int = Field(ge=0, description="the iteration that reached it")
    best_reward: float | None = Field(
        None,
        description="that version's test reward, which breaks ties of success; None: no test "
        "yet (or a run written before it was kept)",
    )
    last_success: float = Field(ge=0, le=1, description="the last test's success rate")
    mastered: bool = Field(
        description="the last test reached the threshold (with until: budget the last task "
        "may have been mastered before, and its best version kept)"
    )


class GoalTest(StrictModel):
    """Adaptive curriculum: the goal task's test after a sampling iteration."""

    sampling_iteration: int = Field(ge=1)
    value: Any = Field(description="the task trained just before")
    success: float = Field(description="the goal task's test success rate")
    reward: float = Field(description="the goal task's test reward")


class RunSummary(StrictModel):
    """A finished trial."""

    format_version: Literal[1] = SUMMARY_VERSION
    trial: int
    seed: int
    preset: str
    curriculum: str
    parameter: str
    training_steps: int = Field(description="environment steps used for training, all tasks")
    tasks: int = Field(description="tasks trained on")
    episodes: int = Field(description="training episodes")
    final_test_reward: float = Field(
        description="the paper's test reward of the final agent; adaptive: of the goal test "
        "after the last sampling iteration"
    )
    final_success: float = Field(description="the success rate of that same test")
    final_retest_reward: float = Field(description="a fresh stochastic test of the final agent")
    final_greedy_success: float = Field(description="the final agent's greedy success rate")
    final_greedy_reward: float = Field(description="the final agent's greedy test reward")
    solved: bool = Field(
        description="the final test of the policy that judged mastery (greedy with a greedy "
        "test, else sampling) reached the curriculum's threshold"
    )
    wall_seconds: float = Field(description="training time, tests included")
    finished_at: float = Field(description="when the trial ended (seconds since the epoch)")
    task_list: list[TaskSummary]
    goal_tests: list[GoalTest] = Field(default_factory=list)
    # The code that made it (a summary written before they were recorded says "unknown").
    version: str = Field(UNKNOWN, pattern=VERSION_PATTERN, description="ballooncomp's version")
    commit: str = Field(
        UNKNOWN, pattern=COMMIT_PATTERN, description="the git commit of the code, or unknown"
    )

    @classmethod
    def read(cls, path: Path) -> RunSummary:
        """The summary in ``path`` (never read through a link, within the size limit); a
        damaged or foreign file is one clear UserError."""
        try:
            data = json.loads(read_text(require_not_link(path), "run summary"))
            return cls.model_validate(data)
        except ConfigError as error:
            raise UserError("; ".join(error.problems)) from None
        except json.JSONDecodeError as error:
            raise UserError(
                f"{path} is not valid JSON ({error.msg}, line {error.lineno})"
            ) from None
        except ValidationError as error:
            problems = "; ".join(explain(error, cls))
            raise UserError(f"{path} is not a run summary of this version: {problems}") from None

    def to_json(self) -> dict[str, Any]:
        return self.model_dump(mode="json")
