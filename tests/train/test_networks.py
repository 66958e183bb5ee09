"""Networks by registered name: the config and the checkpoint name them, files import nothing, a
plug-in registers through the entry-point group; the GRU end to end (recurrent PPO's sequences,
pilots that keep their memory, a trial that learns, resumes after a kill, evaluates, renders
and replays); a trial validates its scenarios once, builds no probe simulator, checks a resume
once and draws its figure from the agent in memory."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from importlib.metadata import EntryPoint
from pathlib import Path

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

import ballooncomp
from ballooncomp.cli import app
from ballooncomp.core import plugins
from ballooncomp.core.errors import ConfigError
from ballooncomp.envs.rollout import Rollout
from ballooncomp.envs.simulator import Simulator
from ballooncomp.scenario import Scenario
from ballooncomp.train import evaluate, networks, rundir
from ballooncomp.train.acting import AgentPilot, TorchPolicy
from ballooncomp.train.config import PPOConfig, TrainConfig, load_train_config
from ballooncomp.train.networks import (
    GRUAgent,
    MLPAgent,
    checked_spec,
    load_agent,
    network,
    register_network,
)
from ballooncomp.train.ppo import PPO, Collector, Sequences, _cut, sequence_length
from ballooncomp.train.runner import Trial

from .conftest import FAST_SHORT

ROOT = Path(__file__).parents[2]
EXAMPLE = ROOT / "examples" / "network"

TINY = FAST_SHORT
GRU = {"network": "gru", "hidden": [16, 16]}


def tiny(**ppo) -> dict:
    return {**TINY, "ppo": {**TINY["ppo"], **ppo}}


@pytest.fixture
def isolated_networks(monkeypatch):
    """Networks registered in the test are forgotten afterwards."""
    monkeypatch.setattr(networks.networks, "entries", dict(networks.networks.entries))


# ---------------------------------------------------------------- names, not code
def test_the_config_names_a_registered_network_and_the_settings_it_takes():
    assert PPOConfig(network="gru").network_settings() == {
        "hidden": (128, 64, 32),
        "activation": "relu",
    }
    cases = {
        'ppo.network="lstm"': "ppo.network: unknown network 'lstm'; known networks: gru, mlp",
        "ppo.shared_network=true": "ppo.shared_network: the gru network takes no shared_network",
        "ppo.network_options.memory=8": "ppo.network_options.memory: unknown key",
        "ppo.network_options.hidden=[8]": "ppo.network_options.hidden: set it as ppo.hidden",
    }
    for setting, message in cases.items():
        key, value = setting.split("=")
        with pytest.raises(ConfigError, match="invalid configuration") as error:
            load_train_config({"ppo": {"network": "gru"}}, **{key: json.loads(value)})
        assert message in str(error.value), str(error.value)


def test_a_file_naming_an_import_path_is_refused_and_imports_nothing(tmp_path, monkeypatch):
    # A module that would leave a mark if anything imported it.
    mark = tmp_path / "imported"
    (tmp_path / "planted.py").write_text(
        f"open({str(mark)!r}, 'w').close()\n"
        "from ballooncomp.train.networks import MLPAgent as Net\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ConfigError, match="ppo.network: unknown network 'planted:Net'"):
        load_train_config({"ppo": {"network": "planted:Net"}})
    agent = MLPAgent(5, (2,), (4,))
    checkpoint = {"agent": {**agent.spec(), "network": "planted:Net"}, "weights": agent.weights()}
    with pytest.raises(rundir.RunDirectoryError, match="agent.network: 'planted:Net' is no net"):
        checked_spec(checkpoint, tmp_path / "version-01.pt")
    assert not mark.exists() and "planted" not in sys.modules


def test_a_plugin_network_registers_through_the_entry_point_group(monkeypatch):
    point = EntryPoint("layernorm", "ballooncomp_layernorm:LayerNormMLP", "ballooncomp.networks")
    monkeypatch.setattr(
        plugins, "entry_points", lambda group: [point] if "networks" in group else []
    )
    monkeypatch.setattr(networks.networks, "entries", dict(networks.networks.entries))
    monkeypatch.setattr(networks.networks, "scanned", False)
    monkeypatch.syspath_prepend(str(EXAMPLE))
    monkeypatch.delitem(sys.modules, "ballooncomp_layernorm", raising=False)
    assert "layernorm" in networks.networks.names()
    assert "ballooncomp_layernorm" not in sys.modules  # listed, not imported until named
    config = load_train_config(EXAMPLE / "train.yaml")
    assert config.resolved_ppo().network_settings() == {
        "hidden": (64, 64),
        "activation": "tanh",
        "eps": 1e-5,
    }
    assert network("layernorm").__name__ == "LayerNormMLP"
    with pytest.raises(ConfigError, match=r"ppo.network_options.eps: must be at most 1"):
        load_train_config(EXAMPLE / "train.yaml", **{"ppo.network_options.eps": 2.0})


def test_an_old_checkpoint_without_a_network_name_loads_as_an_mlp(tmp_path):
    torch.manual_seed(0)
    agent = MLPAgent(67, (2,), (8, 4))
    old = {key: value for key, value in agent.spec().items() if key != "network"}
    loaded = load_agent({"agent": old, "weights": agent.weights()}, tmp_path / "version-01.pt")
    assert type(loaded) is MLPAgent and loaded.spec() == agent.spec()
    assert all(torch.equal(loaded.state_dict()[k], v) for k, v in agent.state_dict().items())


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"hidden": [3_000_000]}, "agent.hidden[0]: must be at most 4096"),
        ({"shared_network": False}, "agent.shared_network: unknown key"),
        ({"activation": None}, "agent.activation: is required"),
        ({"hidden": [8, 4]}, "weights.cell.weight_ih is 48 × 67, but the agent its spec"),
    ],
)
def test_a_gru_checkpoints_spec_is_checked_against_its_own_settings(tmp_path, change, message):
    agent = GRUAgent(67, (2,), (16, 4))
    spec = {**agent.spec(), **change}
    spec = {key: value for key, value in spec.items() if value is not None}
    with pytest.raises(rundir.RunDirectoryError) as error:
        checked_spec({"agent": spec, "weights": agent.weights()}, tmp_path / "version-01.pt")
    assert message in str(error.value), str(error.value)


# ------------------------------------------------------------------ the recurrence
def _gru_samples(rows: int = 40) -> tuple[GRUAgent, object]:
    torch.manual_seed(0)
    agent = GRUAgent(67, (2,), (16, 8))
    scenario = ballooncomp.load_scenario("paper", vertical_speed=0.25)
    collector = Collector(Simulator(scenario, 3, 1), seed=0, memory_size=agent.memory_size)
    samples = collector.collect(agent.policy(), 3 * rows, np.random.default_rng(0))
    return agent, samples


def test_the_updates_sequences_reproduce_the_memory_of_the_rollout():
    agent, samples = _gru_samples()
    assert samples.starts[1:].any()  # episodes began inside the iteration
    assert np.abs(samples.memory).max() > 0.01  # and the memory carried something
    length = sequence_length(40, 10)
    assert length == 10
    zeros = np.zeros(samples.rewards.shape)
    sequences = Sequences.of(samples, length, zeros, zeros, zeros, torch.from_numpy)
    with torch.no_grad():
        _, _, memories = agent.unroll(sequences.observations, sequences.memory, sequences.starts)
    # What each step started from, as the update's unroll has it, is what the pilot carried.
    started = torch.where(sequences.starts[1:, :, None], 0.0, memories[:-1])
    stored = torch.from_numpy(_cut(samples.memory, length))
    assert torch.equal(sequences.memory, stored[0])
    assert torch.allclose(started, stored[1:], atol=1e-6)
    # And the update learns from them.
    learner = PPO(agent, PPOConfig(network="gru", hidden=(16, 8), minibatch_size=20, epochs=2))
    before = agent.weights()
    stats = learner.update(samples, np.random.default_rng(0))
    assert all(np.isfinite(value) for value in stats.values())
    assert any(not torch.equal(before[k], v) for k, v in agent.weights().items())


def test_a_recurrent_pilot_keeps_its_memory_and_clears_it_where_an_episode_starts():
    torch.manual_seed(1)
    agent = GRUAgent(67, (2,), (16, 8))
    policy = agent.policy()
    assert isinstance(policy, TorchPolicy) and policy.memory_size == 16
    seen = []

    class Watching(AgentPilot):
        def act(self, view, rng):
            seen.append((view.flat.copy(), view.starts.copy()))
            return super().act(view, rng)

    scenario = ballooncomp.load_scenario("paper", vertical_speed=0.25)
    rollout = Rollout(Simulator(scenario, 2, 1), Watching(policy, greedy=True), seed=0)
    actions = [rollout.step().actions for _ in range(60)]
    observations = torch.from_numpy(np.stack([flat for flat, _ in seen]))
    starts = torch.from_numpy(np.stack([start for _, start in seen]))
    assert starts[1:].any()  # worlds started again within the flight
    with torch.no_grad():
        logits, _, _ = agent.unroll(observations, torch.zeros(2, 16), starts)
        forgetful, _, _ = agent.unroll(observations, torch.zeros(2, 16), torch.ones_like(starts))
    assert np.array_equal(logits.argmax(-1).numpy(), np.stack(actions))
    assert not torch.allclose(logits, forgetful)  # the memory mattered


def test_a_gru_trial_masters_the_fast_task(tmp_path):
    config = {
        "preset": "fast",
        "ppo": {"network": "gru", "hidden": [32, 32]},
        "curriculum": {"schedule": "custom", "values": [0.25], "max_iterations": 12},
        "seed": 0,
    }
    summary = Trial(TrainConfig(**config), tmp_path / "run").run()
    assert summary.solved and summary.final_greedy_success == 1.0, summary.task_list


def test_a_gru_run_resumes_after_a_kill_and_evaluates_renders_and_replays(tmp_path):
    config_file = tmp_path / "gru.json"
    config_file.write_text(json.dumps(tiny(**GRU)))
    command = [sys.executable, "-m", "ballooncomp", "train", str(config_file), "--quiet"]
    reference, killed = tmp_path / "reference", tmp_path / "killed"
    subprocess.run([*command, "--out", str(reference), "--no-figure"], check=True)
    # Killed in the middle of the first task (episodes and their memory in flight), at an exact
    # instant: its second unit logged, its state not saved.
    process = subprocess.run(
        [*command, "--out", str(killed)],
        env={**os.environ, rundir.KILL_AT: "unit:2"},
        capture_output=True,
        text=True,
    )
    assert process.returncode == -signal.SIGKILL, process.stderr
    resumed = subprocess.run([*command, "--out", str(killed), "--resume"], capture_output=True)
    assert resumed.returncode == 0, resumed.stderr
    for name in (rundir.TRAIN, rundir.TEST):
        assert (killed / name).read_text() == (reference / name).read_text()
    assert (killed / rundir.FLIGHT).is_file()
    checkpoint = rundir.load_checkpoint(rundir.checkpoint_path(killed, 2))
    assert checkpoint["agent"]["network"] == "gru" and checkpoint["agent"]["hidden"] == [16, 16]
    runner = CliRunner()
    for args in (
        ["eval", killed, "--episodes", "3"],
        ["render", killed, "--out", tmp_path / "flights.png", "--attempts", "2"],
        ["replay", killed, "--out", tmp_path / "replay.html"],
    ):
        result = runner.invoke(app, [str(a) for a in args], env={"COLUMNS": "200"})
        assert result.exit_code == 0, result.output
    assert (tmp_path / "flights.png").is_file() and (tmp_path / "replay.html").is_file()


def test_the_example_network_trains_and_its_checkpoints_reload(tmp_path, monkeypatch):
    monkeypatch.setattr(networks.networks, "entries", dict(networks.networks.entries))
    monkeypatch.syspath_prepend(str(EXAMPLE))
    from ballooncomp_layernorm import LayerNormMLP

    register_network(LayerNormMLP)
    config = tiny(network="layernorm", hidden=[16], network_options={"eps": 1e-4})
    Trial(TrainConfig(**config), tmp_path / "run").run()
    policy, checkpoint = evaluate.load_policy(tmp_path / "run")
    assert isinstance(policy, TorchPolicy) and type(policy.agent) is LayerNormMLP
    assert checkpoint["agent"]["network"] == "layernorm" and checkpoint["agent"]["eps"] == 1e-4


# ------------------------------------------------------------ one validation per run
def test_a_trial_validates_each_scenario_once(tmp_path, monkeypatch):
    validated = []
    original = Scenario.model_validate.__func__

    def counting(cls, data, *args, **kwargs):
        validated.append(data)
        return original(cls, data, *args, **kwargs)

    monkeypatch.setattr(Scenario, "model_validate", classmethod(counting))
    Trial(TrainConfig(**TINY), tmp_path / "run").run()
    assert len(validated) == 3  # the final scenario, and the two tasks of the curriculum


def test_a_trial_builds_no_probe_and_keeps_its_test_simulators(tmp_path, monkeypatch):
    built = []
    original = Simulator.__init__

    def counting(self, scenario, num_envs=1, num_balloons=1, **kwargs):
        built.append((scenario.balloon.vertical_speed, num_envs, num_balloons))
        original(self, scenario, num_envs, num_balloons, **kwargs)

    monkeypatch.setattr(Simulator, "__init__", counting)
    Trial(TrainConfig(**TINY), tmp_path / "run").run()
    # The final test's (which gives the agent its sizes), one collector and one test simulator
    # per task: six tests and two final tests fly in three simulators.
    assert sorted(built) == sorted(
        [(0.125, 25, 1), (0.25, 8, 1), (0.25, 4, 1), (0.125, 8, 1), (0.125, 4, 1)]
    )


def test_a_resume_checks_the_run_once(tmp_path, monkeypatch):
    out = tmp_path / "run"
    Trial(TrainConfig(**TINY), out).run()
    checked = []
    original = rundir.require_run

    def counting(run):
        checked.append(run)
        return original(run)

    monkeypatch.setattr(rundir, "require_run", counting)
    result = CliRunner().invoke(app, ["train", "--out", str(out), "--resume", "--no-figure"])
    assert result.exit_code == 0, result.output
    assert len(checked) == 1


def test_the_figure_is_drawn_from_the_trained_agent_in_memory(tmp_path, monkeypatch):
    def unread(*args, **kwargs):
        raise AssertionError("the figure read the run back from disk")

    monkeypatch.setattr(evaluate, "load_policy", unread)
    config_file = tmp_path / "tiny.json"
    config_file.write_text(json.dumps(TINY))
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["train", str(config_file), "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    assert (out / rundir.FLIGHT).is_file()


@pytest.mark.parametrize("network", ["mlp", "gru"])
def test_a_task_action_prior_starts_the_policy_at_nothing(network):
    """ppo.task_action_prior: the fresh policy takes the task's action 0 (nothing) with that
    probability, the others alike; the climb part and a one-part action are untouched."""
    agent = networks.make_agent(network, 10, (2, 4), {}, True)
    agent.prefer_nothing(0.95)
    observations = torch.zeros(1, 10)
    if agent.memory_size:
        logits = agent.step(observations, torch.zeros(1, agent.memory_size))[0]
    else:
        logits = agent(observations)[0]
    task = torch.softmax(logits[0, 2:], -1)
    assert task[0].item() == pytest.approx(0.95, abs=0.01)
    assert torch.allclose(task[1:], task[1:].mean(), atol=0.005)
    single = networks.make_agent(network, 10, (2,), {}, True)
    before = single.weights()
    single.prefer_nothing(0.95)
    assert all(torch.equal(before[k], v) for k, v in single.weights().items())
