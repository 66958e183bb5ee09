"""The benchmark's protocol and its score (docs/benchmark.md has them in words).

Each task is flown on its reference scenario (``task:<id>``), under a *condition*
(:data:`CONDITIONS`): ``reference`` as it is; ``forecast``, the pilot shown the briefing while
each episode flies a truth drawn with errors (:data:`FORECAST_ERRORS`); ``thermal``, a hot-air
balloon that answers late (:data:`THERMAL_SITE` where the scenario has no site); ``fleet``,
:data:`FLEET_BALLOONS` balloons in each world, learners paid the points of each balloon's
rank among them (the task's ``rank`` reward, PettingZoo's; the test still scores results). An
algorithm trains within a
budget of environment steps (:data:`BUDGET`), then its policy (greedy for a learner) flies
:data:`TEST_EPISODES` test episodes, seeded apart from training. Each test episode is worth
its result's ``result`` reward (:func:`~ballooncomp.task.scoring.result_rewards`: 0 without a
result; for smaller-is-better, ``1 − result / scale``, at least 0; else ``result / scale``), a
number of the task's own result alone; an algorithm's *score* is the mean over its episodes.
The *normalised* score puts the random pilot's score at 0 and the ceiling's at 1 on the same
task and condition: ``(score − random) / (ceiling − random)``, undefined where the ceiling
does no better than random (or cannot fly the task). The ceiling (:data:`CEILING`) is the
planner where the wind flown is the one known, the oracle where it is drawn.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ballooncomp.envs.rollout import Flight
from ballooncomp.envs.simulator import Simulator
from ballooncomp.scenario import Scenario, load_scenario
from ballooncomp.scenario.builtin import REFERENCE_PREFIX
from ballooncomp.task import registry
from ballooncomp.task.scoring import result_rewards

#: training steps per task and seed, the same for every learner
BUDGET = 300_000
#: test episodes per task, algorithm and seed
TEST_EPISODES = 100
#: the baselines that define the normalised score's 0 and 1
ZERO, ONE = "random", "planner"
#: below this gap between the ceiling and random, the normalised score is undefined
MIN_GAP = 1e-9
#: what a task is flown under, the first its reference as it is
CONDITIONS = ("reference", "forecast", "thermal", "fleet")
REFERENCE = CONDITIONS[0]
#: the score's 1 per condition: the planner where the wind is known, the oracle where drawn
CEILING = {"reference": ONE, "forecast": "oracle", "thermal": ONE, "fleet": ONE}
#: the forecast condition's drawn truths (examples/scenarios/perturbed.yaml's): the field
#: turned by up to ±15°, its speeds scaled by 0.8–1.2, each altitude turned by 10° (sd)
FORECAST_ERRORS = {"rotation_deg": 15.0, "speed_scale": [0.8, 1.2], "layer_rotation_deg": 10.0}
#: the thermal condition's site where a scenario has none: the cube is 10 km by 3 km high, a
#: step a minute (the paper's wind of 0.05 a step is then 8.3 m/s)
THERMAL_SITE = {"size_m": 10_000.0, "ceiling_m": 3_000.0, "step_s": 60.0}
#: a thermal balloon's burn runs the burner this share of a step (floating: about 3 in 5)
THERMAL_BURN_SHARE = 1.0 / 3.0
#: the fleet condition's balloons per world, learned among and tested among: the field of a
#: small competition, and the multi-balloon training docs/multi-agent.md measures
FLEET_BALLOONS = 8


def balloons(condition: str) -> int:
    """How many balloons fly together in each world under ``condition``: one, but the fleet's."""
    return FLEET_BALLOONS if condition == "fleet" else 1


def reference_scenario(task_id: str) -> Scenario:
    """The scenario a task is benchmarked on: its reference scenario."""
    return load_scenario(f"{REFERENCE_PREFIX}{task_id}")


def components(task_id: str) -> dict[str, dict[str, Any]]:
    """The parts of a task's reference scenario that are scored apart
    (:meth:`~ballooncomp.task.Task.components`: a mixture's tasks), by name: their task fields."""
    scenario = reference_scenario(task_id)
    parts = registry.get_task(task_id).components(scenario.task.params)
    for name in parts:
        if not (
            0 < len(name) <= 100 and name.isascii() and all(c.isalnum() or c in "-_" for c in name)
        ):
            raise ValueError(
                f"task {task_id!r} names a component {name!r}: use 1-100 letters, digits, - and _"
            )
    return parts


def condition_scenario(task_id: str, condition: str, part: str | None = None) -> Scenario:
    """The task's reference scenario under ``condition`` (one of :data:`CONDITIONS`); with
    ``part``, that component of it flown alone (:func:`components`)."""
    whole = _condition_scenario(task_id, condition)
    if part is None:
        return whole
    fields = components(task_id)[part]
    return load_scenario(whole, **{f"task.{name}": value for name, value in fields.items()})


def _condition_scenario(task_id: str, condition: str) -> Scenario:
    reference = reference_scenario(task_id)
    if condition == REFERENCE:
        return reference
    if condition == "forecast":
        return load_scenario(
            reference, wind_observation="forecast", wind_randomization=FORECAST_ERRORS
        )
    if condition == "thermal":
        site = THERMAL_SITE if reference.site is None else reference.site.model_dump()
        envelope = {"burn_s": float(site["step_s"]) * THERMAL_BURN_SHARE}
        return load_scenario(
            reference, site=site, **{"balloon.kind": "thermal", "balloon.envelope": envelope}
        )
    if condition == "fleet":  # the balloons' rank among their world's: a competition's points
        return load_scenario(reference, **{"task.reward": "rank"})
    raise ValueError(f"unknown condition {condition!r}; use one of {', '.join(CONDITIONS)}")


def episode_values(flights: Sequence[Flight], scenario: Scenario) -> np.ndarray:
    """Each test episode's worth, (len(flights),): its result's ``result`` reward, 0 without."""
    task = Simulator(scenario, 1, 1).task
    results = np.array(
        [np.nan if flight.result is None else flight.result for flight in flights], dtype=float
    )
    return result_rewards(results, task.better, task.scale)


def normalised(score: float, zero: float | None, one: float | None) -> float | None:
    """``score`` on the scale where ``zero`` (random) is 0 and ``one`` (the planner) 1; None
    where either is missing or the planner does no better than random."""
    if zero is None or one is None or one - zero < MIN_GAP:
        return None
    return (score - zero) / (one - zero)
