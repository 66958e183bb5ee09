"""The simulator every front end is a view of: the seam of the batch of one, the same episode
in every front end, seeding, success."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ballooncomp
from ballooncomp.envs.conventions import OUTCOME_CODES, InvalidSeedError
from ballooncomp.envs.parallel import BalloonParallelEnv
from ballooncomp.envs.rollout import Rollout
from ballooncomp.envs.simulator import Simulator
from ballooncomp.envs.single import BalloonEnv
from ballooncomp.envs.vector import BalloonVectorEnv
from ballooncomp.pilots.scripted import PlanPilot
from ballooncomp.scenario.builtin import builtin
from ballooncomp.task import registry


def randomised() -> dict:
    """The paper's scenario with a randomised wind and a launch area: seeds decide episodes."""
    data = builtin("paper")
    data["wind_randomization"] = {"rotation_deg": 20, "speed_scale": [0.8, 1.2], "noise": 0.005}
    data["balloon"] = {
        "launch_area": {"low": [0.4, 0.4, 0.0], "high": [0.6, 0.6, 0.0]},
        "vertical_speed": 0.05,
    }
    return data


def the_same(first, second) -> bool:
    """Equal as the flights see them: bit for bit, NaN equal to NaN."""
    first, second = np.asarray(first), np.asarray(second)
    return first.dtype == second.dtype and first.tobytes() == second.tobytes()


#: every built-in task (the example plug-in jdm is checked by its own tests)
TASKS = [task for task in registry.task_ids() if task != "jdm"]


@settings(max_examples=150, deadline=None)
@given(
    start=st.tuples(st.floats(0, 1), st.floats(0, 1), st.floats(0, 1)),
    vertical_speed=st.sampled_from([0.025, 0.05, 0.1, 0.25, 1 / 3]),
    task=st.sampled_from(["paper", "hwz", "xdt", *(f"task:{task}" for task in TASKS)]),
    actions=st.lists(st.tuples(st.integers(0, 1), st.integers(0, 9)), min_size=1, max_size=40),
    felt_steps=st.sampled_from([0, 3]),
)
def test_the_batch_of_one_steps_bit_for_bit_as_the_batched_step(
    start, vertical_speed, task, actions, felt_steps
):
    """The seam of the batch of one (its step and its launch in Python scalars, its observation
    rows kept) against the batched code, for every task: the same outcomes, world, rewards,
    results and observations, before and after the end of a flight and across a new launch."""
    scenario = ballooncomp.load_scenario(
        task, start=start, vertical_speed=vertical_speed, felt_steps=felt_steps
    )
    one, batched = Simulator(scenario), Simulator(scenario)
    assert one.advance == one._advance_one and one._launch_one  # the seam is taken
    batched.advance, batched._launch_one = batched._advance_batch, False
    for sim in (one, batched):
        sim.reset(seed=0)
    choices = one.actions.task
    for number, (vertical, task_action) in enumerate(actions):
        if number == len(actions) // 2:  # a new launch halfway, as after an episode's end
            for sim in (one, batched):
                sim.reset()
        chosen = (
            np.array([[vertical]])
            if choices == 1
            else np.array([[[vertical, task_action % choices]]])
        )
        # on past the end of the flight: ended balloons must agree too
        outcomes = [sim.step(chosen) for sim in (one, batched)]
        for field in outcomes[0]._fields:
            first, second = (getattr(outcome, field) for outcome in outcomes)
            assert the_same(first, second), field
        for name in ("coords", "previous_coords", "start_coords", "vertical_speed", "alive"):
            assert the_same(getattr(one.world, name), getattr(batched.world, name)), name
        for name in ("left_cube", "steps", "felt"):
            assert the_same(getattr(one.world, name), getattr(batched.world, name)), name
        assert the_same(one.episode_reward, batched.episode_reward)
        assert the_same(one.results(), batched.results())
        assert the_same(one.success(), batched.success())
        observed, expected = one.observe_one(), batched.observe()
        for name, value in observed.items():
            assert the_same(value, expected[name][0, 0]), name


def flight_in_every_front_end(scenario, actions, seed):
    """The same seed and actions in the single, vector, parallel env and a rollout: positions,
    rewards and ends of each."""
    records = {}
    single = BalloonEnv(scenario)
    _, info = single.reset(seed=seed)
    track = [info["position"]]
    for action in actions:
        _, _, terminated, truncated, info = single.step(action)
        track.append(info["position"])
        if terminated or truncated:
            break
    records["single"] = (np.array(track), info["is_success"])

    vector = BalloonVectorEnv(3, scenario)  # envs 1 and 2 may end first: they autoreset
    _, info = vector.reset(seed=seed)
    track = [info["position"][0]]
    for action in actions:
        _, _, terminated, truncated, info = vector.step(np.array([action, 0, 1]))
        track.append(info["position"][0])
        if terminated[0] or truncated[0]:
            break
    records["vector"] = (np.array(track), bool(info["is_success"][0]))

    parallel = BalloonParallelEnv(scenario, num_balloons=1)
    _, infos = parallel.reset(seed=seed)
    track = [infos["balloon_0"]["position"]]
    for action in actions:
        _, _, _, _, infos = parallel.step({"balloon_0": action})
        track.append(infos["balloon_0"]["position"])
        if not parallel.agents:
            break
    records["parallel"] = (np.array(track), infos["balloon_0"]["is_success"])

    flight = Rollout(Simulator(scenario), PlanPilot(actions), seed=seed, restart=False).run(1)[0]
    records["rollout"] = (flight.positions, flight.success)
    return records


@pytest.mark.parametrize("seed", [0, np.int64(7)])
def test_every_front_end_flies_the_same_episode_from_the_same_seed(seed):
    scenario = ballooncomp.load_scenario(randomised())
    plan = [1] * 8 + [0] * 30
    records = flight_in_every_front_end(scenario, plan, seed)
    reference, success = records.pop("single")
    assert len(reference) > 2
    for name, (track, succeeded) in records.items():
        np.testing.assert_array_equal(track, reference, err_msg=name)
        assert succeeded == success, name


def test_the_six_step_flight_succeeds_in_every_front_end():
    scenario = ballooncomp.load_scenario("paper", vertical_speed=0.25)
    for name, (track, succeeded) in flight_in_every_front_end(
        scenario, [1, 1, 1, 0, 0, 0], 0
    ).items():
        assert succeeded and len(track) == 7, name


@pytest.mark.parametrize("bad", [-1, 1.5, "3", True])
def test_every_front_end_refuses_a_bad_seed(bad):
    for reset in (
        BalloonEnv().reset,
        BalloonVectorEnv(2).reset,
        BalloonParallelEnv(num_balloons=2).reset,
        Simulator(ballooncomp.load_scenario("paper")).reset,
    ):
        with pytest.raises(InvalidSeedError, match="non-negative integer or None"):
            reset(seed=bad)


def test_no_seed_draws_fresh_generators_each_first_reset():
    scenario = ballooncomp.load_scenario(randomised())
    starts = set()
    for _ in range(3):
        sim = Simulator(scenario)
        sim.reset()
        starts.add(tuple(sim.world.coords[:, 0, 0].tolist()))
    assert len(starts) == 3


def test_success_is_the_tasks_own_and_ends_every_episode():
    # XDT's reward is the distance flown: its success is lasting the time limit in the cube.
    scenario = ballooncomp.load_scenario("xdt", max_steps=10, time_limit=10, actions=3)
    env = ballooncomp.make(scenario)
    env.reset(seed=0)
    for _ in range(10):
        _, reward, terminated, _, info = env.step(1)  # hold on the ground
    assert terminated and reward > 0 and info["is_success"] is True
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(0)  # below the ground: a landing, no success
    assert terminated and info["is_success"] is False
    assert OUTCOME_CODES[info["outcome"]] == "landed"
    assert (info["result"], info["has_result"]) == (0.0, True)  # landed where it launched
