"""Training configuration: PPO presets, the test protocol, curricula, and a whole trial.

Every field has a one-line description; the CLI's help and docs/training.md come from them.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, PrivateAttr, ValidationError, field_validator, model_validator

from ballooncomp.core.errors import ConfigError, FieldProblem, describe_value, explain
from ballooncomp.core.schema import Seed, StrictModel
from ballooncomp.scenario import Scenario, load_scenario
from ballooncomp.scenario.overrides import changed_fields
from ballooncomp.train.explore import ExplorationConfig
from ballooncomp.train.networks import PPO_SETTINGS, Activation, HiddenSizes, network_settings
from ballooncomp.train.schedules import (
    ALONG_PLAN,
    ALONG_PLAN_SHARES,
    CURRICULA,
    GUIDE_PARAMETER,
    VALUED,
    fixed_schedule,
    listed,
)


class PPOConfig(StrictModel):
    """PPO's hyper-parameters and network (the paper's for the `paper` preset, docs/paper.md)."""

    num_envs: int = Field(
        1, ge=1, le=100_000, description="environments stepped together while collecting"
    )
    steps_per_iteration: int = Field(
        1000,
        ge=1,
        le=10_000_000,
        description="training steps per iteration, all environments together",
    )
    epochs: int = Field(10, ge=1, le=1000, description="passes over each iteration's samples")
    minibatch_size: int = Field(32, ge=1, le=1_000_000, description="samples per gradient step")
    learning_rate: float = Field(
        2.5e-4, gt=0, description="Adam's learning rate, one optimizer per network"
    )
    gamma: float = Field(0.99, gt=0, le=1, description="discount γ")
    gae_lambda: float = Field(0.9, ge=0, le=1, description="GAE λ")
    clip: float = Field(0.1, gt=0, description="PPO's clip ε")
    grad_clip_value: float | None = Field(
        0.5, gt=0, description="clip every gradient element to ± this (None: off)"
    )
    grad_clip_norm: float | None = Field(
        None, gt=0, description="clip each network's gradient norm to this (None: off)"
    )
    entropy_coef: float = Field(0.0, ge=0, description="weight of the entropy bonus")
    normalize_advantages: bool = Field(False, description="normalise advantages per minibatch")
    orthogonal_init: bool = Field(
        False, description="orthogonal weights, zero biases, small policy head"
    )
    task_action_prior: float | None = Field(
        None,
        gt=0,
        lt=1,
        description="where the task has an action of its own (a marker, a declaration): the "
        "fresh policy's probability of its action 0, nothing (a random drop every other step "
        "ends most flights at once); None: as initialised",
    )
    network: str = Field(
        "mlp",
        max_length=100,
        description="the network: a registered name (mlp, gru, or a plug-in's; docs/training.md)",
    )
    hidden: HiddenSizes = Field((128, 64, 32), description="hidden layer sizes of actor and critic")
    activation: Activation = Field("relu", description="the activation between hidden layers")
    shared_network: bool = Field(
        False, description="one trunk of hidden layers for actor and critic (the paper: separate)"
    )
    network_options: dict[str, Any] = Field(
        default_factory=dict,
        max_length=100,
        description="the network's settings besides hidden, activation and shared_network",
    )

    @model_validator(mode="after")
    def _divisible(self) -> PPOConfig:
        if self.steps_per_iteration % self.num_envs:
            raise FieldProblem.at(
                ("steps_per_iteration",),
                not_a_multiple(self.steps_per_iteration, self.num_envs, "num_envs"),
            )
        return self

    @model_validator(mode="after")
    def _network(self) -> PPOConfig:
        self.network_settings()  # a registered network, and settings it takes
        return self

    def network_settings(self) -> dict[str, Any]:
        """The network's settings, validated by it (a FieldProblem says what is wrong)."""
        defaults = {key: PPOConfig.model_fields[key].default for key in PPO_SETTINGS}
        return network_settings(self.network, self.model_dump(), self.network_options, defaults)


def not_a_multiple(steps: int, slots: int, what: str) -> str:
    """What is wrong with an iteration's steps that the collecting slots do not divide, and the
    nearest values that would do."""
    below, above = steps - steps % slots, steps - steps % slots + slots
    nearest = f"{below} or {above}" if below else f"{above}"
    return f"{steps} is not a multiple of {what} {slots}: use a multiple, e.g. {nearest}"


class TestConfig(StrictModel):
    """The test after every iteration (the paper's by default): a success rate."""

    steps: int = Field(
        5000, ge=1, le=10_000_000, description="test steps in all, shared by the test environments"
    )
    envs: int = Field(
        25,
        ge=1,
        le=100_000,
        description="test environments run side by side (25 × 200 steps = 5000)",
    )
    greedy: bool = Field(False, description="test with the most likely action instead of sampling")
    episodes: int | None = Field(
        None, ge=1, le=1_000_000, description="test this many episodes instead of `steps` steps"
    )


@dataclass(frozen=True)
class Preset:
    """A named protocol: PPO's settings and the test that judges mastery, each under the fields
    a config gives (`ppo`, `curriculum.test`)."""

    ppo: dict[str, Any]
    test: dict[str, Any]


PRESETS: dict[str, Preset] = {
    # The paper's protocol, exactly (docs/paper.md).
    "paper": Preset(ppo={}, test={}),
    # Ours (docs/performance.md has every variant measured): the paper's PPO with mastery
    # judged on the greedy policy, so that the agent a trial ends with lands with its most
    # likely actions (ten greedy episodes side by side are the test: in a deterministic world
    # all ten fly alike, and the batch costs about one), and a cheaper sample: 8 environments
    # collect together, 512-step iterations are cut into 128-sample minibatches (a quarter of
    # the gradient steps, whose fixed cost is most of an update), with CleanRL's orthogonal
    # initialisation and per-minibatch advantage normalisation, a 6× learning rate, GAE λ
    # 0.95 and an entropy bonus of 0.02 (which keeps the greedy flight near the shortest).
    "fast": Preset(
        ppo={
            "num_envs": 8,
            "steps_per_iteration": 512,
            "minibatch_size": 128,
            "learning_rate": 1.5e-3,
            "gae_lambda": 0.95,
            "entropy_coef": 0.02,
            "normalize_advantages": True,
            "orthogonal_init": True,
        },
        test={"greedy": True, "envs": 10, "episodes": 10},
    ),
}


class AdaptiveConfig(StrictModel):
    """The paper's adaptive curriculum (Algorithm 3)."""

    start: Any = Field(0.25, description="the start task's parameter value")
    goal: Any = Field(0.025, description="the goal task's parameter value")
    samples: int = Field(
        20, ge=1, le=10_000, description="candidate tasks drawn per sampling iteration"
    )
    reward_min: float = Field(
        0.2, ge=0, description="R_min: a candidate's test reward must be at least this"
    )
    reward_max: float = Field(0.5, ge=0, description="R_max: ... and below this")
    snap: float = Field(
        1.01, ge=1, description="a candidate within this factor of the goal becomes the goal"
    )
    sampling_iterations: int = Field(
        10,
        ge=1,
        le=1000,
        description="iterations of the algorithm, the start task's training included",
    )


#: the one parameter the named schedules are defined for (their values are vertical speeds)
NAMED_PARAMETER = "balloon.vertical_speed"


class CurriculumConfig(StrictModel):
    """Which tasks to train on, in which order, how each is tested, and when to move on."""

    schedule: Literal[(*CURRICULA, "custom", ALONG_PLAN)] = Field(  # type: ignore[valid-type]
        "fast",
        description=f"a named curriculum ({listed(list(CURRICULA))}), custom with `values`, "
        f"or {ALONG_PLAN}: start along the planner's flight, a share of it flown for the pilot "
        f"(`values`, default {ALONG_PLAN_SHARES}), the last share 0",
    )
    values: list[Any] | None = Field(
        None,
        max_length=10_000,
        description=f"the parameter's value per task (schedule custom; {ALONG_PLAN}: the shares)",
    )
    parameter: str = Field(
        NAMED_PARAMETER,
        description="the scenario field the curriculum varies (dotted path); the named "
        "schedules are vertical speeds, so another parameter needs custom values",
    )
    threshold: float = Field(
        0.75, ge=0, le=1, description="success rate at which a task counts as mastered"
    )
    max_iterations: int = Field(
        100, ge=1, le=100_000, description="iterations per task before moving on anyway"
    )
    max_steps: int | None = Field(
        None,
        ge=1,
        le=1_000_000_000,
        description="training steps per task before moving on anyway (None: max_iterations only)",
    )
    total_steps: int | None = Field(
        None,
        ge=1,
        le=1_000_000_000,
        description="training steps of the whole trial: once used, it ends on the task it "
        "reached, with its final tests (None: no budget but the tasks')",
    )
    until: Literal["mastered", "budget"] = Field(
        "mastered",
        description="when training on the last task stops: once it is mastered or out of its "
        "iterations or steps (the paper's), or only when the trial's total_steps are used "
        "(where a flight can still be bettered after it succeeds, e.g. on the result reward)",
    )
    test: TestConfig = Field(TestConfig(), description="the test after every iteration")
    adaptive: AdaptiveConfig = Field(
        AdaptiveConfig(), description="settings of the adaptive curriculum"
    )

    @model_validator(mode="before")
    @classmethod
    def _along_plan(cls, data: Any) -> Any:
        """along_plan varies the guide's share: its parameter, and its shares by default."""
        if not isinstance(data, Mapping) or data.get("schedule") != ALONG_PLAN:
            return data
        if data.get("parameter", GUIDE_PARAMETER) != GUIDE_PARAMETER:
            raise FieldProblem.at(
                ("parameter",),
                f"schedule {ALONG_PLAN} varies {GUIDE_PARAMETER}, not "
                f"{describe_value(data['parameter'])}: "
                "remove parameter (or use schedule custom)",
            )
        return {"parameter": GUIDE_PARAMETER, "values": ALONG_PLAN_SHARES, **data}

    @model_validator(mode="after")
    def _shares(self) -> CurriculumConfig:
        """along_plan's shares lie in [0, 1), the last 0: the final task is the whole flight."""
        if self.schedule != ALONG_PLAN:
            return self
        for i, value in enumerate(self.values or []):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < 1:
                raise FieldProblem.at(
                    ("values", i),
                    f"{describe_value(value)} is no share of the planner's flight: give a "
                    "number in [0, 1)",
                )
        if not self.values or self.values[-1] != 0:
            raise FieldProblem.at(
                ("values",),
                f"the last share is {describe_value(self.values[-1] if self.values else None)}: "
                "end with 0, "
                "so that the final task is the whole flight",
            )
        return self

    @model_validator(mode="after")
    def _values(self) -> CurriculumConfig:
        if self.schedule == "custom" and not self.values:
            raise FieldProblem.at(
                ("values",), "schedule custom needs a list of values, one per task"
            )
        if self.schedule not in VALUED and self.values is not None:
            raise FieldProblem.at(
                ("values",),
                f"only schedules {listed(list(VALUED), 'and')} take values (schedule is "
                f"{self.schedule})",
            )
        unset = {"start", "goal"} - self.adaptive.model_fields_set
        if self.schedule == "adaptive" and self.parameter != NAMED_PARAMETER and unset:
            raise FieldProblem.at(
                ("adaptive", sorted(unset)[0]),
                f"the adaptive schedule's default start and goal are vertical speeds; give "
                f"adaptive.start and adaptive.goal as values of {self.parameter!r}",
            )
        if self.schedule == "adaptive" and self.until != "mastered":
            raise FieldProblem.at(
                ("until",),
                "the adaptive schedule has no last task: it ends by its goal tests; remove "
                "until (or use a fixed schedule)",
            )
        if self.until == "budget" and self.total_steps is None:
            raise FieldProblem.at(
                ("until",),
                "until budget trains the last task until the trial's total_steps are used: "
                "give total_steps (or remove until)",
            )
        if self.schedule == "adaptive" and self.total_steps is not None:
            raise FieldProblem.at(
                ("total_steps",),
                "the adaptive schedule ends by its sampling iterations: remove total_steps "
                "(or give max_steps per task)",
            )
        named = self.schedule not in (*VALUED, "adaptive")
        if named and self.parameter != NAMED_PARAMETER:
            raise FieldProblem.at(
                ("parameter",),
                f"the {self.schedule} schedule gives vertical speeds, not values of "
                f"{self.parameter!r}; use schedule custom with values for it, or parameter "
                f"{NAMED_PARAMETER}",
            )
        return self


def _over_preset(preset: Mapping[str, Any], given: Mapping[str, Any]) -> dict[str, Any]:
    base = dict(preset)
    if "steps" in given and "episodes" not in given:
        base.pop("episodes", None)
    return {**base, **given}


class TrainConfig(StrictModel):
    """One trial: a scenario, a curriculum, PPO and a seed."""

    scenario: Any = Field(
        "paper", description="the final task's scenario: a built-in name, a file, or a mapping"
    )
    preset: Literal["paper", "fast"] = Field(
        "paper",
        description="protocol preset: PPO's settings and the mastery test (paper: the paper's; "
        "fast: ours, greedy); `ppo` and `curriculum.test` override their fields",
    )
    ppo: dict[str, Any] = Field(
        default_factory=dict, description="PPO fields that differ from the preset"
    )
    curriculum: CurriculumConfig = Field(CurriculumConfig(), description="the curriculum")
    seed: Seed = Field(0, description="seed of everything random in the trial, below 2³²")
    trial: int = Field(
        0, ge=0, le=1_000_000, description="the trial's number, recorded in the metrics"
    )
    exploration: ExplorationConfig = Field(
        ExplorationConfig(), description="an exploration bonus on training rewards"
    )
    device: str = Field("cpu", description="torch device: cpu, cuda or cuda:N (mps, xpu)")
    balloons: int = Field(
        1,
        ge=1,
        le=100_000,
        description="balloons per environment; >1 trains one shared policy for all",
    )
    observe_others: bool = Field(
        False,
        description="each balloon observes the other balloons of its world (their positions "
        "and, with felt steps, the winds they felt); needs balloons > 1, and the agent flies "
        "in worlds of that many balloons",
    )

    @model_validator(mode="before")
    @classmethod
    def _preset_test(cls, data: Any) -> Any:
        """The preset's test under the fields a config gives (as `ppo` over the preset's PPO);
        a config that gives `steps` and not `episodes` counts steps, not the preset's episodes."""
        if not isinstance(data, Mapping):
            return data
        name = data.get("preset", "paper")
        preset = PRESETS.get(name) if isinstance(name, str) else None
        if preset is None or not preset.test:
            return data  # the paper's test, or a bad preset name the field's check reports
        curriculum = data.get("curriculum", {})
        if isinstance(curriculum, CurriculumConfig):
            given = {}
            if "test" in curriculum.model_fields_set:
                given = curriculum.test.model_dump(include=curriculum.test.model_fields_set)
            test = TestConfig(**_over_preset(preset.test, given))
            return {**data, "curriculum": curriculum.model_copy(update={"test": test})}
        if not isinstance(curriculum, Mapping):
            return data
        given = curriculum.get("test", {})
        if not isinstance(given, Mapping):
            return data  # not a mapping: the field's check reports it
        return {**data, "curriculum": {**curriculum, "test": _over_preset(preset.test, given)}}

    @field_validator("device")
    @classmethod
    def _device(cls, value: str) -> str:
        """A device torch can train on (``meta`` holds no data, ``cuda:x`` is no device); whether
        this machine has it is checked when the trial starts."""
        if not re.fullmatch(r"(cpu|cuda|mps|xpu)(:[0-9]{1,3})?", value):
            raise ValueError(
                f"{value!r} is not a device to train on; use cpu, cuda or cuda:N (or mps, xpu "
                "where the machine has one)"
            )
        return value

    # What validating the configuration built, kept for the trial: each scenario is validated
    # once per run (a run validates its configuration once, and the trial flies these).
    _final: Scenario = PrivateAttr()
    _tasks: TaskScenarios = PrivateAttr()
    _ppo_config: PPOConfig = PrivateAttr()

    @model_validator(mode="after")
    def _scenarios(self) -> TrainConfig:
        """The final scenario and every task of the curriculum are valid scenarios, checked
        before anything runs (an invalid value would otherwise train its predecessors and then
        fail)."""
        try:
            self._final = final = load_scenario(self.scenario)
        except ConfigError as error:
            raise FieldProblem([(("scenario",), problem) for problem in error.problems]) from None
        curriculum = self.curriculum
        if curriculum.schedule == ALONG_PLAN:
            self._final = final = along_plan_final(final)
            steps = len(final.guide.actions)  # type: ignore[union-attr]
            for i, share in enumerate(curriculum.values[:-1]):  # type: ignore[index]
                if int(share * steps) == 0:
                    raise FieldProblem.at(
                        ("curriculum", "values", i),
                        f"a share of {share:g} of the planner's {steps}-step flight is no step: "
                        "give a larger share (only the last is 0)",
                    )
        if curriculum.schedule == "adaptive":
            named = {
                ("adaptive", "start"): curriculum.adaptive.start,
                ("adaptive", "goal"): curriculum.adaptive.goal,
            }
        elif curriculum.schedule in VALUED:
            named = {("values", i): value for i, value in enumerate(curriculum.values or [])}
        else:
            named = {
                ("values", i): value for i, value in enumerate(fixed_schedule(curriculum.schedule))
            }
        if curriculum.parameter == NAMED_PARAMETER and final.balloon.vertical_speed_range:
            raise FieldProblem.at(
                ("curriculum", "parameter"),
                f"the scenario draws its vertical speed (balloon.vertical_speed_range "
                f"{list(final.balloon.vertical_speed_range)}), so a curriculum over "
                f"{NAMED_PARAMETER} would change nothing; give another parameter (e.g. "
                "max_steps with schedule custom) or remove the range",
            )
        self._tasks = TaskScenarios(final, curriculum.parameter)
        problems = []
        for path, value in named.items():
            try:
                self._tasks(value)
            except ConfigError as error:
                problems += [
                    (("curriculum", *path), f"{value!r} as {curriculum.parameter}: {problem}")
                    for problem in error.problems
                ]
        if problems:
            raise FieldProblem(problems)
        return self

    @model_validator(mode="after")
    def _ppo(self) -> TrainConfig:
        from pydantic import ValidationError

        from ballooncomp.core.errors import problems

        try:
            self._ppo_config = ppo = PPOConfig.model_validate(
                {**PRESETS[self.preset].ppo, **self.ppo}
            )
        except ValidationError as error:
            raise FieldProblem(
                [(("ppo", *path), message) for path, message in problems(error, PPOConfig)]
            ) from None
        if self.observe_others and self.balloons < 2:
            raise FieldProblem.at(
                ("observe_others",),
                f"observes the other balloons, but balloons is {self.balloons}: "
                "set balloons to 2 or more (or observe_others to false)",
            )
        slots = ppo.num_envs * self.balloons
        if ppo.steps_per_iteration % slots:
            raise FieldProblem.at(
                ("ppo", "steps_per_iteration"),
                not_a_multiple(ppo.steps_per_iteration, slots, "num_envs × balloons ="),
            )
        return self

    @property
    def final_scenario(self) -> Scenario:
        """The final task's scenario, as validated."""
        return self._final

    @property
    def task_scenarios(self) -> TaskScenarios:
        """The scenario of each task of the curriculum, by its parameter value."""
        return self._tasks

    def resolved_ppo(self) -> PPOConfig:
        """PPO's settings: the preset's, under the fields the configuration gives."""
        return self._ppo_config

    def as_run(self) -> dict[str, Any]:
        """The configuration as run: the scenario in full and the PPO fields after the preset.
        Fields added later are left out where they are at their defaults (the network's: the
        mlp, no options; the curriculum's ``until``: mastered), so that a run made before
        they existed reads as one made now and resumes."""
        data = self.model_dump(mode="json")
        data["scenario"] = self._final.to_dict()
        data["ppo"] = self._ppo_config.model_dump(mode="json")
        for section, model, key in (
            ("ppo", PPOConfig, "network"),
            ("ppo", PPOConfig, "network_options"),
            ("curriculum", CurriculumConfig, "until"),
        ):
            if data[section][key] == model.model_fields[key].get_default(call_default_factory=True):
                del data[section][key]
        return data


class NoPlannedFlight(FieldProblem):
    """along_plan's final scenario has no planned flight to start along (drawn episodes)."""


def along_plan_final(final: Scenario) -> Scenario:
    """The final scenario of an along_plan curriculum: ``final`` with the planner's flight as
    its guide, at a share of 0 (the task itself); a scenario that has it already is kept (a run
    read back is not planned again)."""
    from ballooncomp.core.errors import UserError
    from ballooncomp.pilots.scripted import guide_flight

    if final.guide is not None:
        if final.guide.share != 0:
            raise FieldProblem.at(
                ("scenario", "guide", "share"),
                f"is {final.guide.share}, but schedule {ALONG_PLAN} sets the guide's share per "
                "task: set it to 0, or remove the guide",
            )
        return final
    try:
        plan = guide_flight(final)
    except UserError as error:
        raise NoPlannedFlight.at(
            ("curriculum", "schedule"),
            f"{ALONG_PLAN} starts along the planner's flight, and there is none: {error}; use "
            "another schedule",
        ) from None
    return load_scenario(final, guide={"actions": plan.tolist(), "share": 0.0})


class TaskScenarios:
    """The scenario of each task of a curriculum: the final one with its ``parameter`` (a
    dotted path) at a value, validated once per value (a ConfigError names what is wrong)."""

    def __init__(self, final: Scenario, parameter: str) -> None:
        self.final, self.parameter = final, parameter
        self._built: dict[str, Scenario] = {}

    def __call__(self, value: Any) -> Scenario:
        key = json.dumps(value, sort_keys=True, default=repr)
        if key not in self._built:
            self._built[key] = load_scenario(self.final, **{self.parameter: value})
        return self._built[key]

    def judged(self, value: Any) -> Scenario:
        """The scenario the tests of the task at ``value`` fly (:func:`judged_scenario`)."""
        key = "judged " + json.dumps(value, sort_keys=True, default=repr)
        if key not in self._built:
            self._built[key] = judged_scenario(self(value))
        return self._built[key]


def judged_scenario(scenario: Scenario) -> Scenario:
    """The scenario an agent trained on ``scenario`` is tested on: the same, but on the ``rank``
    reward its ``result`` reward. A greedy policy's test flights cannot be told apart by rank
    (alone, a field of one wins; in a fleet its clones tie, and a tie for the best is a win for
    each), so a rank-trained agent is judged by the results its ranks are made of. Where the
    result reward is refused (a mixture under rules), the scenario as it is."""
    if scenario.task.params.reward != "rank":
        return scenario
    try:
        return load_scenario(scenario, **{"task.reward": "result"})
    except ConfigError:
        return scenario


def load_train_config(
    source: str | Path | Mapping[str, Any] | None = None,
    *,
    within: Path | None = None,
    **overrides: Any,
) -> TrainConfig:
    """A training configuration from a YAML/TOML/JSON file or a mapping, with overrides.

    ``overrides`` set fields by dotted path (``curriculum.schedule``, ``ppo.learning_rate``);
    ``None`` values are ignored (unset command-line flags). ``within``: the file is a run
    directory's (shared), so it and every file its scenario names must lie in that folder.
    Problems raise ConfigError.
    """
    from ballooncomp.core.files import confined, read_config_file
    from ballooncomp.scenario import load_shared_scenario
    from ballooncomp.scenario.overrides import apply_overrides

    if source is None:
        data, label = {}, "the training options"
    elif isinstance(source, Mapping):
        data, label = dict(source), "the given mapping"
    else:
        path = Path(source)
        if within is not None:  # a link out of the run is refused before it is read
            confined(within, path, "the run")
        if not path.exists():
            raise ConfigError(
                [f"no training config file {str(source)!r}; see examples/train/ for some"]
            )
        data, label = read_config_file(path), str(path)
        if not isinstance(data, Mapping):
            raise ConfigError(
                [f"{path} must hold a mapping of training fields, got {type(data).__name__}"]
            )
        # A scenario given by a relative path is relative to the config file.
        scenario = data.get("scenario")
        if within is None and isinstance(scenario, str) and (path.parent / scenario).exists():
            data = {**data, "scenario": str(path.parent / scenario)}
    data = apply_overrides(data, {k: v for k, v in overrides.items() if v is not None})
    if within is not None and isinstance(data.get("scenario"), str | Mapping):
        # the run's scenario reads its wind files from the run (which carries them)
        scenario = load_shared_scenario(data["scenario"], within, f"{label}, its scenario")
        data = {**data, "scenario": scenario}
    try:
        return TrainConfig.model_validate(data)
    except ValidationError as error:
        raise ConfigError(explain(error, TrainConfig), label) from None


def run_config(run: Path) -> TrainConfig:
    """The training configuration a run directory was made with, validated; what it names is
    read inside the run only."""
    from ballooncomp.train import rundir

    rundir.require_run(run)
    try:
        return load_train_config(Path(run) / rundir.CONFIG, within=Path(run))
    except ConfigError as error:
        raise rundir.RunDirectoryError(
            f"{error} (the run directory's config.yaml is damaged)"
        ) from None


def config_changes(kept: Mapping[str, Any], asked: Mapping[str, Any]) -> list[str]:
    """Each field in which two configurations as run (``TrainConfig.as_run``) differ, as a line."""
    return [
        f"{key}: the run has {old!r}, this asks for {new!r}"
        for key, old, new in changed_fields(kept, asked)
    ]
