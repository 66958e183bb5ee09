"""The task plug-in contract.

A task is what turns a flight into a competition: where the goals are, what the pilot observes of
them, the reward, when the task ends a balloon's flight, and each balloon's competition *result*
(for ranking). The world (physics) knows none of this.

Every method works on the whole batch, E environments × N balloons, with numpy arrays shaped
(E, N, ...). A task instance belongs to one batch: it may keep per-balloon state (marks dropped,
goals declared, a chosen goal) as arrays of that shape, and resets it in :meth:`Task.reset`.

Write a task by subclassing :class:`Task`, declaring a pydantic ``Config`` for its parameters, and
registering it under the entry-point group ``ballooncomp.tasks`` (see docs/tasks.md). Check it with
:func:`ballooncomp.testing.check_task`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, NamedTuple

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

# the cube's coordinates, defined in the core (wind configs use them too), part of the contract
from ballooncomp.core.schema import Point as Point
from ballooncomp.core.schema import Unit as Unit
from ballooncomp.task.scoring import result_rewards
from ballooncomp.world import World, copy_into
from ballooncomp.world.site import ResultUnit

#: the name of result-only state in a task's state (a best track point's values,
#: :class:`ballooncomp.task.marks.BestTrackPoint`): :meth:`Task.verdict_state` leaves it out,
#: wherever it is nested
RESULT_ONLY = "best_track_point"

#: what a task parameter measures where a task file gives it in the site's units (``ballooncomp
#: score``, docs/competitions.md): a point (x, y metres east and north of the site's south-west
#: corner, z metres above the ground), a list of points, a distance (metres) or a duration
#: (seconds, made whole steps)
SiteQuantity = Literal["point", "points", "distance", "duration"]


class TaskConfig(BaseModel):
    """Base for a task's parameters: unknown keys, NaN and infinite numbers are errors, and, as
    in every ballooncomp config, a boolean is not a number and a count is an integer (strict
    validation). A tuple field takes a list only when declared ``Annotated[tuple[...], LISTS]``
    (``ballooncomp.core.schema.LISTS``), as :data:`Point` is."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)

    reward: Literal["sparse", "result", "rank"] | None = Field(
        None,
        description="the RL reward: sparse (the task's own; 1 on success for most), result (a "
        "score of the competition result when the flight ends), or rank (the FAI points of the "
        "result within the world's field, / 1000, when all its flights have ended); default: "
        "the task's",
    )
    result_scale: float | None = Field(
        None,
        gt=0,
        description="reward result: a smaller-is-better result of this scores 0 (0 scores 1); "
        "a larger-is-better one is divided by it; default: the task's",
    )


def constant(values: Any, dtype: Any = None) -> np.ndarray:
    """A read-only array of ``values``: a task's constant, which :meth:`Task.state` leaves out
    (it saves the writable arrays, the task's state)."""
    array = np.array(values, dtype=dtype)
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class Part:
    """One scored part of a task: a flight of several tasks has one per task."""

    name: str
    better: Literal["smaller", "larger"]
    results: np.ndarray  # (E, N); NaN: no result
    unit: ResultUnit = "distance"  # what the results measure (the task's ``result_unit``)
    #: what the results are measured to before ranking, in the site's units (the task's
    #: ``result_resolution``); None: the unit's default (``ballooncomp.world.site``)
    resolution: float | None = None


@dataclass(frozen=True)
class Limit:
    """A distance limit of a task whose infringement the rules grade (rule 13.3) rather than
    void: a minimum or maximum distance between marks (ELB's legs, ANG's marker from the
    launch). ``values`` (E, N) are the distances flown, NaN where not yet measured. A task that
    declares its limits (:meth:`Task.limits`) gives its result even when they are infringed;
    the rules (``ballooncomp.task.rules``) then take 20 task points per % of infringement (the
    task's limits added up) and void the result beyond 25 %."""

    name: str
    values: np.ndarray
    min: float | None = None
    max: float | None = None

    def kept(self) -> np.ndarray:
        """Where each value lies within the limit (or is not measured), (E, N) bool."""
        values = np.asarray(self.values, dtype=np.float64)
        low = -np.inf if self.min is None else self.min
        high = np.inf if self.max is None else self.max
        with np.errstate(invalid="ignore"):
            return ~np.isfinite(values) | ((values >= low) & (values <= high))


def within(limits: Sequence[Limit]) -> np.ndarray | bool:
    """Where every limit is kept: for a sparse reward that pays only an uninfringed flight."""
    kept: np.ndarray | bool = True
    for limit in limits:
        kept = kept & limit.kept()
    return kept


@dataclass(frozen=True)
class ObservationKey:
    """One entry a task adds to the observation: per balloon, ``shape`` floats in [low, high]."""

    shape: tuple[int, ...]
    low: float
    high: float
    description: str = ""


class TaskStep(NamedTuple):
    """A task's verdict on one step, each (E, N).

    ``reward``: this step's reward. ``finished``: the task ends the balloon's flight (goal
    reached, marker dropped for good, the task's own time limit), a *termination*.
    """

    reward: np.ndarray
    finished: np.ndarray


@dataclass(frozen=True)
class Batch:
    """The shape of the batch a task instance serves, and the scenario's episode length."""

    num_envs: int
    num_balloons: int
    max_steps: int


@dataclass(frozen=True)
class Learning:
    """How a generic trainer learns a task (the benchmark's ``ours``, docs/benchmark.md).

    ``curriculum``: its reverse curriculum — ``vertical_speed``, the balloon's vertical speed
    lowered from fast to the task's (where what makes a flight hard is the balloon's slowness:
    the goal far in steps), or ``along_plan``, the pilot handed the balloon further and further
    back along the planner's flight (where the flight's ending is what must be learned first:
    a marker dropped or a goal declared at the right place). ``reward``: the reward mode it
    learns from where the scenario leaves ``task.reward`` unset (None: the task's default),
    e.g. ``result`` where success alone is a needle a random flight never finds.
    ``stages``: along the planner's flight, how many stages the handover moves back in, evenly
    (5: at 80 %, 60 %, 40 %, 20 % of the flight, then at the launch; None: the curriculum's
    default), more where each step back must be small to be learned.
    ``task_action_prior``: where the task has an action of its own, the fresh policy's
    probability of its action 0, nothing (None: as initialised), for a flight-ending action
    that, taken at random, ends the flights before they reach what is to be learned.
    """

    curriculum: Literal["vertical_speed", "along_plan"] = "vertical_speed"
    reward: Literal["sparse", "result", "rank"] | None = None
    stages: int | None = None
    task_action_prior: float | None = None

    def __post_init__(self) -> None:
        if self.curriculum not in ("vertical_speed", "along_plan"):
            raise ValueError(
                f"Learning.curriculum is 'vertical_speed' or 'along_plan', not {self.curriculum!r}"
            )
        if self.reward not in (None, "sparse", "result", "rank"):
            raise ValueError(
                f"Learning.reward is None, 'sparse', 'result' or 'rank', not {self.reward!r}"
            )
        if self.stages is not None and (
            self.curriculum != "along_plan"
            or isinstance(self.stages, bool)
            or not isinstance(self.stages, int)
            or not 1 <= self.stages <= 100
        ):
            raise ValueError(
                f"Learning.stages is None or, with curriculum 'along_plan', a whole number from "
                f"1 to 100; not {self.stages!r} with curriculum {self.curriculum!r}"
            )
        prior = self.task_action_prior
        if prior is not None and (
            isinstance(prior, bool) or not isinstance(prior, (int, float)) or not 0 < prior < 1
        ):
            raise ValueError(
                f"Learning.task_action_prior is None or a probability in (0, 1), not {prior!r}"
            )

    def shares(self) -> list[float] | None:
        """The guide's shares of the stages along the planner's flight (None: the default)."""
        if self.stages is None:
            return None
        return [round(1 - k / self.stages, 12) for k in range(1, self.stages + 1)]


class Task(ABC):
    """A competition task, batched over E environments × N balloons.

    Class attributes to set:
      * ``Config`` — a :class:`TaskConfig` subclass, the task's part of a scenario file;
      * ``better`` — ``"smaller"`` or ``"larger"``: which results rank higher;
      * ``task_actions`` — choices of the task's own action beside up/down (1 = none). With
        more than one, the action becomes (vertical, task) and :meth:`decide` and :meth:`step`
        receive the task part, e.g. 0 = nothing, 1 = drop a marker, 2… = declare a goal. Set
        it on the instance in ``__init__`` when it depends on the config (K candidates);
      * ``name`` — the competition name, e.g. "Judge Declared Goal";
      * ``aliases`` — short keyword overrides of the task's parameters, e.g.
        ``{"goal": "task.goal"}``, so that ``gymnasium.make(id, goal=...)`` sets them.

      * ``reward_default`` — the reward mode when the config leaves it unset (``sparse``);
      * ``result_scale`` — the result that scores 0 (smaller is better) or 1 (larger) in the
        ``result`` reward mode, when the config leaves it unset;
      * ``result_description`` — what the result measures, for the catalogue and scoreboards,
        e.g. "distance marker–goal";
      * ``learning`` — how a generic trainer learns it (:class:`Learning`: its curriculum and
        the reward it learns from).

    The call order in an episode: ``reset`` for the envs that start, then per step ``decide``
    (the pilots' decisions before the move), the world moves, and ``step`` judges it;
    ``results`` may be read at any time.
    """

    Config: ClassVar[type[TaskConfig]] = TaskConfig
    better: ClassVar[Literal["smaller", "larger"]] = "smaller"
    task_actions: ClassVar[int] = 1
    name: ClassVar[str] = ""
    aliases: ClassVar[dict[str, str]] = {}
    reward_default: ClassVar[Literal["sparse", "result", "rank"]] = "sparse"
    result_scale: ClassVar[float] = 1.0
    result_description: ClassVar[str] = ""
    learning: ClassVar[Learning] = Learning()
    #: what the result measures, so that a site can state it in metres, minutes or km²:
    #: distance (cube units), area (cube units²), steps, degrees or count
    result_unit: ClassVar[ResultUnit] = "distance"
    #: the resolution results are measured to before they are ranked (scorers measure to 1 m,
    #: 1 s, 0.01°), in the site's units of ``result_unit`` (m, km², min, °); None: the unit's
    #: default (``SITE_RESOLUTIONS``; without a site ``CUBE_RESOLUTIONS``, in cube units)
    result_resolution: ClassVar[float | None] = None
    #: the parameters a task file may give in the site's units, by name, and what each
    #: measures (:data:`SiteQuantity`); the others are given as a scenario gives them (cube
    #: units), e.g. ``{"goal": "point", "radius": "distance"}``
    site_fields: ClassVar[dict[str, SiteQuantity]] = {}

    def __init__(self, config: TaskConfig, batch: Batch) -> None:
        self.config = config
        self.batch = batch
        self.shape = (batch.num_envs, batch.num_balloons)

    @property
    def reward_mode(self) -> Literal["sparse", "result", "rank"]:
        """The RL reward this instance pays: the config's, else the task's default."""
        return self.config.reward or self.reward_default

    @property
    def marker_action(self) -> int | None:
        """The task action that drops a marker: a recorded flight's marker drops (a logger's)
        are fed to the task as this action at the step they were made. By default the
        catalogue's convention (``ballooncomp.task.marks.DROP``, 1) for a task with actions,
        None for one without; a task whose actions mean otherwise overrides it."""
        return 1 if self.task_actions > 1 else None

    @property
    def meaningful_task_actions(self) -> int:
        """How many of the task actions (0 up to this) mean something in this batch: all of
        them by default. The planner searches these only. A task made of others whose action
        is as wide as the widest of them says less where it flies one (a mixture always
        flying its ``chosen`` task: that task's)."""
        return self.task_actions

    @property
    def scale(self) -> float:
        """The ``result`` mode's scale: the config's, else the task's."""
        return self.config.result_scale or self.result_scale

    @classmethod
    def reference(cls) -> dict[str, Any]:
        """Scenario fields that make the task's reference scenario, on top of the paper's (its
        wind, launch and 200 steps) with the task's default parameters: what
        ``ballooncomp/<ID>-v0`` flies, e.g. ``{"max_steps": 100}``. Empty by default."""
        return {}

    @classmethod
    def components(cls, config: TaskConfig) -> dict[str, dict[str, Any]]:
        """The tasks this one is made of that a policy learned on the whole can fly one at a
        time, with the same observation and action spaces: each a name (letters, digits, ``-``
        and ``_``) and the task fields that fly it alone, e.g. a mixture's
        ``{"jdg": {"chosen": 0}, ...}``. The benchmark scores an agent on each apart (its
        per-task score, beside the agents that learned that task alone). Nothing by
        default."""
        return {}

    # ----------------------------------------------------------- to implement
    @abstractmethod
    def observation_keys(self) -> dict[str, ObservationKey]:
        """The task's part of each balloon's observation, e.g. ``{"goal": ObservationKey((3,),...)}``."""

    @abstractmethod
    def observe(self, world: World) -> dict[str, np.ndarray]:
        """Values for :meth:`observation_keys`, each shaped (E, N, *key.shape).

        Return read-only arrays (e.g. ``np.broadcast_to`` views) for values that do not change;
        writable arrays are copied by the front ends, so a task may return its own state.
        """

    @abstractmethod
    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        """Judge the step the world just took.

        ``left`` (E, N, read-only): balloons that left the cube this step (their flight is over;
        the world checked this before any goal). ``task_action`` (E, N): the task's own action (0 means
        "nothing"), or ``None`` when the task has no action. ``world.alive`` is already false
        for those that left; ``world.previous_coords`` holds where the step started (where the
        pilot decided, e.g. where a marker is dropped).
        """

    @abstractmethod
    def results(self, world: World) -> np.ndarray:
        """Each balloon's competition result now, (E, N) float; NaN means "no result".

        What a landing means is the task's rule, said here: a balloon that sank to the floor
        is in ``world.left_cube`` and ``world.landed``, its touchdown point in
        ``world.landing`` (``world.last_point()``: the position, or that point once landed).
        A task that scores landings (the landing as its mark or last track point) gives no
        result only where ``world.escaped`` (left through a side or the ceiling); the default
        idiom, ``np.where(world.left_cube, np.nan, ...)``, gives a landing no result.
        """

    # ------------------------------------------------------- may override
    def result_reward(self, world: World) -> np.ndarray:
        """What the ``result`` reward mode pays each balloon whose flight ends now, (E, N): its
        result's reward (:func:`~ballooncomp.task.scoring.result_rewards`, by ``better`` and
        :attr:`scale`). A task whose balloons are scored by different rules overrides it (the
        mixture: each balloon's drawn task's)."""
        return result_rewards(self.results(world), self.better, self.scale)

    def reset(  # noqa: B027 - an optional hook: most tasks keep no state of their own
        self, world: World, env_ids: np.ndarray, rngs: Sequence[np.random.Generator]
    ) -> None:
        """Start new episodes for ``env_ids`` (an index array or a slice).

        Called after the world has launched those envs' balloons. ``rngs[env]`` is env's
        seeded generator: draw every random number from it, never from global state.
        """

    def decide(self, world: World, task_action: np.ndarray | None) -> None:  # noqa: B027
        """The pilots' decisions at the start of a step, before the world moves: a declaration
        (a goal, a launch site) made with the task action. ``world.steps`` is the number of
        steps flown so far (0 at the first). At the first step a task may move its balloons'
        launch points with ``world.launch_from``, which is how a pilot chooses where to
        launch. Nothing by default."""

    def state(self) -> dict[str, Any]:
        """The task's per-balloon state, for a trial's resume state: by default every writable
        numpy array attribute (constants may be read-only views) and the ``state()`` of every
        attribute that has one (a :class:`~ballooncomp.task.marks.Marks`). Arrays only, no
        objects: resume files never hold code."""
        found: dict[str, Any] = {}
        for name, value in vars(self).items():
            if isinstance(value, np.ndarray) and value.flags.writeable:
                found[name] = value.copy()
            elif (
                hasattr(value, "state")
                and hasattr(value, "restore")
                and not isinstance(value, World)
            ):
                found[name] = value.state()
        return found

    def verdict_state(self) -> dict[str, Any]:
        """The part of :meth:`state` a reward or a verdict may depend on: all of it but the
        result-only state, wherever nested (a :class:`~ballooncomp.task.marks.BestTrackPoint`:
        a flight's best track point changes its result, never what the task decides). A task
        whose verdict state is empty judges a flight by where and when it is, which the
        planner's search over positions needs."""
        return _verdict_part(self.state())

    def restore(self, state: dict[str, Any]) -> None:
        """Write a :meth:`state` back in place; a missing or misshapen array is a ValueError."""
        for name, current in self.state().items():
            if name not in state:
                raise ValueError(f"the task's state lacks {name!r}")
            if isinstance(current, dict):
                getattr(self, name).restore(state[name])
            else:
                copy_into(getattr(self, name), state[name], name)

    def episode_config(self, env: int) -> dict[str, Any]:
        """Task fields (dotted, under the task) that fix the episode environment ``env`` flies
        as drawn at its reset: a task that draws a goal per episode gives the goal and turns
        the drawing off, so that the episode can be planned or flown again as a scenario of
        its own. Nothing by default (a task that draws nothing)."""
        return {}

    def episode_label(self, env: int) -> str:
        """What environment ``env``'s episode is, in a report of episodes by kind (held-out
        evaluation): the task's name by default; a task that draws which task to fly names it."""
        return self.name

    def parts(self, world: World) -> list[Part]:
        """The task's scored parts: one (its name, ``better``, ``results``) by default; a flight
        of several tasks gives one per task, each scored on its own."""
        return [
            Part(
                self.name,
                self.better,
                self.results(world),
                self.result_unit,
                self.result_resolution,
            )
        ]

    def penalties(self, world: World) -> np.ndarray:
        """Task penalty points per balloon, (E, N), deducted from its points for the task
        after scoring, never below 0 (the FAI rules' task penalties); none by default."""
        return np.zeros(self.shape)

    def competition_penalties(self, world: World) -> np.ndarray:
        """Competition penalty points per balloon, (E, N), deducted from its competition total
        (the FAI rules' competition penalties, e.g. a prohibited zone's): a flight's
        contribution to the total may go below 0. None by default."""
        return np.zeros(self.shape)

    def limits(self, world: World) -> list[Limit]:
        """The task's distance limits whose infringement the rules grade (:class:`Limit`, rule
        13.3): declare them, and give the result even when they are infringed; the rules take
        the task points and void the result beyond 25 %. None by default."""
        return []

    def flight_record(self, env: int, balloon: int) -> dict[str, Any]:
        """What a flight record keeps of the task for one balloon, as plain data: its marks,
        declarations, infringements (``{"marks": [[step, x, y, z], ...]}``); nothing by default."""
        return {}

    def success(self, world: World, episode_reward: np.ndarray) -> np.ndarray:
        """Whether each balloon's flight succeeded, (E, N) bool, read when its episode ends.

        ``episode_reward`` (E, N) is the reward each balloon collected this episode. By default
        the task's reward criterion: a positive episode reward (JDG: the goal was reached).
        Override it where reward is not a success signal (a dense or a distance reward): the
        front ends report it as ``info["is_success"]`` and evaluation, mastery and figures use
        it, never the reward itself.
        """
        return episode_reward > 0

    @classmethod
    def scenario_problems(
        cls, config: TaskConfig, scenario: Any
    ) -> list[tuple[tuple[str, ...], str]]:
        """Problems of this task's parameters within a scenario, as (path in task, message).

        The scenario reports them like any other field error: a task time limit longer than
        the episode, a goal ring that excludes the launch point. ``scenario`` is the
        :class:`~ballooncomp.scenario.Scenario`, validated except for this check (typed loosely
        here: scenarios sit a layer above the task contract).
        """
        return []

    def drawing(self) -> Drawing:
        """What figures draw of the task: its goals and their radii, its areas and zones
        (nothing by default)."""
        return Drawing()


def _verdict_part(state: dict[str, Any]) -> dict[str, Any]:
    """``state`` without its result-only entries, and without the groups left empty."""
    kept: dict[str, Any] = {}
    for name, value in state.items():
        if name == RESULT_ONLY:
            continue
        if isinstance(value, dict):
            value = _verdict_part(value)
            if not value:
                continue
        kept[name] = value
    return kept


@dataclass(frozen=True)
class Drawing:
    """The task's part of a figure: goals (K, 3), each with a radius drawn around it or not,
    and areas (scoring areas, prohibited zones, airspaces): ``ballooncomp.task.areas`` shapes."""

    goals: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    #: per goal, the radius within which it counts (K,), or None to draw the goals alone
    radii: np.ndarray | None = None
    areas: tuple[Any, ...] = ()
