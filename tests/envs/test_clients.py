"""The tools RL users already have, used unchanged: Gymnasium's and SB3's checkers and wrappers,
SB3's success logging, torchrl's GymEnv, SuperSuit's vector wrappers; the episode length they read."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
from gymnasium.wrappers import FlattenObservation, NormalizeObservation

import ballooncomp
from ballooncomp.core.errors import ConfigError, UnknownOptionError

IDS = sorted(env_id for env_id in gymnasium.registry if env_id.startswith("ballooncomp/"))
THERMAL = {"balloon.kind": "thermal", "site": {"size_m": 10_000, "ceiling_m": 3000, "step_s": 10}}
MODES = [{}, {"observation": "flat"}, {"wind_observation": "forecast"}, THERMAL]


def caught_warnings(function, *args) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        function(*args)
    return [str(w.message) for w in caught]


@pytest.mark.parametrize("mode", MODES, ids=["dict", "flat", "forecast", "thermal"])
@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_and_sb3_check_env_are_silent(env_id, mode):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    assert caught_warnings(gymnasium_check_env, gymnasium.make(env_id, **mode).unwrapped) == []
    assert caught_warnings(sb3_check_env, gymnasium.make(env_id, **mode)) == []


def test_every_dict_entry_is_a_1d_box():
    for env_id in IDS:
        space = gymnasium.make(env_id).observation_space
        assert all(len(box.shape) == 1 for box in space.spaces.values()), env_id


def test_the_flat_observation_is_the_papers_67_floats_in_the_documented_order():
    flat = gymnasium.make("ballooncomp/JDG-v0", observation="flat")
    nested = FlattenObservation(gymnasium.make("ballooncomp/JDG-v0"))
    assert flat.observation_space.shape == (67,) == nested.observation_space.shape
    first, _ = flat.reset(seed=3)
    again, _ = nested.reset(seed=3)
    np.testing.assert_array_equal(first, again)
    position_and_goal = np.float32([0.5, 0.5, 0.0, 0.4, 0.5, 0.0])
    np.testing.assert_array_equal(first[:6], position_and_goal)
    assert first[-1] == np.float32(0.025)  # the vertical speed closes it
    for action in (1, 1, 0):
        np.testing.assert_array_equal(flat.step(action)[0], nested.step(action)[0])


def test_normalize_observation_steps_the_flat_env():
    env = NormalizeObservation(gymnasium.make("ballooncomp/JDG-v0", observation="flat"))
    env.reset(seed=0)
    for _ in range(20):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()


def test_sb3_logs_the_success_rate_from_is_success():
    from stable_baselines3 import PPO

    env = gymnasium.make("ballooncomp/JDG-v0", vertical_speed=0.25, observation="flat")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, verbose=0)
    model.learn(256)
    assert len(model.ep_success_buffer) > 0  # filled from info["is_success"] at episode ends


def test_torchrl_gymenv_makes_and_rolls_out():
    torchrl = pytest.importorskip("torchrl", reason="torchrl is in the [test] extra")
    from torchrl.envs import GymEnv

    env = GymEnv("ballooncomp/JDG-v0", observation="flat")  # it probes with frameskip=1
    rollout = env.rollout(5)
    assert rollout["observation"].shape[-1] == 67 and torchrl is not None


def test_supersuit_vectorises_the_parallel_env_with_every_agent_kept():
    supersuit = pytest.importorskip("supersuit", reason="SuperSuit is in the [test] extra")
    env = ballooncomp.make_parallel("paper", num_balloons=4, observation="flat", keep_agents=True)
    vector = supersuit.pettingzoo_env_to_vec_env_v1(env)
    vector = supersuit.concat_vec_envs_v1(vector, 2, num_cpus=0, base_class="gymnasium")
    observations, _ = vector.reset(seed=0)
    assert observations.shape == (8, 67)
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(60):  # random pilots leave the cube within a few steps: episodes restart
        observations, rewards, terminations, truncations, _ = vector.step(rng.integers(0, 2, 8))
        ends += int(terminations.sum() + truncations.sum())
    assert observations.shape == (8, 67) and rewards.shape == (8,) and ends >= 8


def test_supersuit_black_death_takes_the_flat_observation():
    supersuit = pytest.importorskip("supersuit", reason="SuperSuit is in the [test] extra")
    env = supersuit.black_death_v3(
        ballooncomp.make_parallel("paper", num_balloons=3, observation="flat")
    )
    observations, _ = env.reset(seed=0)
    # balloon_0 leaves the cube at once; the others fly on, and it stays with zeros
    observations, *_ = env.step({"balloon_0": 0, "balloon_1": 1, "balloon_2": 1})
    observations, *_ = env.step({"balloon_0": 0, "balloon_1": 1, "balloon_2": 1})
    assert set(observations) == {"balloon_0", "balloon_1", "balloon_2"}
    assert not observations["balloon_0"].any() and observations["balloon_1"].shape == (67,)


# ------------------------------------------------------------------------ episode length
def test_the_spec_states_the_scenarios_episode_length():
    assert gymnasium.make("ballooncomp/JDG-v0").spec.max_episode_steps == 200
    assert gymnasium.make("ballooncomp/XDT-v0").spec.max_episode_steps == 100
    assert gymnasium.make("ballooncomp/JDG-v0", max_steps=50).spec.max_episode_steps == 50
    vector = ballooncomp.make_vec("ballooncomp/JDG-v0", num_envs=2)
    assert vector.spec.max_episode_steps == 200


CALM = {"wind.speed": [[[0.0, 0.0, 0.0]] * 2] * 2}  # the paper's stations, no wind


def hover_until_truncated(env) -> int:
    env.reset(seed=0)
    for step in range(1, 1000):
        _, _, terminated, truncated, _ = env.step(1)  # hold: on the ground for good
        assert not terminated
        if truncated:
            return step
    raise AssertionError("never truncated")


@pytest.mark.parametrize("length", [50, 300])
def test_max_steps_changes_the_episode_length_in_every_front_end(length):
    env = gymnasium.make("ballooncomp/JDG-v0", actions=3, max_steps=length, **CALM)
    assert env.spec.max_episode_steps == length
    assert hover_until_truncated(env) == length
    made = ballooncomp.make("paper", actions=3, max_episode_steps=length, **CALM)
    assert hover_until_truncated(made) == length
    vector = gymnasium.make_vec(
        "ballooncomp/JDG-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        actions=3,
        max_episode_steps=length,
    )
    assert vector.unwrapped.scenario.max_steps == length


@pytest.mark.parametrize(("limit", "ends"), [(50, 50), (300, 200)])
def test_gymnasiums_time_limit_shortens_and_the_scenarios_end_comes_first(limit, ends):
    """gymnasium.make's max_episode_steps is Gymnasium's TimeLimit, as for any environment:
    below the scenario's 200 steps it ends the episode; above, the scenario's end comes first
    (no environment can see its wrappers, and this one does not look for them)."""
    env = gymnasium.make("ballooncomp/JDG-v0", actions=3, max_episode_steps=limit, **CALM)
    assert hover_until_truncated(env) == ends
    assert env.unwrapped.scenario.max_steps == 200


def test_a_max_steps_the_scenario_refuses_is_an_error():
    with pytest.raises(ConfigError, match="time_limit: 100 exceeds max_steps 50"):
        gymnasium.make("ballooncomp/XDT-v0", max_steps=50)  # its time_limit is 100


def test_an_unknown_keyword_is_a_type_error_as_python_raises():
    with pytest.raises(TypeError, match="unexpected keyword argument 'frameskip'") as error:
        gymnasium.make("ballooncomp/JDG-v0", frameskip=1)
    assert isinstance(error.value, UnknownOptionError)
    with pytest.raises(TypeError, match="unexpected keyword argument 'radius_'"):
        ballooncomp.make_vec("paper", num_envs=2, radius_=0.1)
