"""PPO's parts: GAE by hand, Adam on the flat buffer, the numpy policy, one update."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import ballooncomp
from ballooncomp.envs.vector import BalloonVectorEnv
from ballooncomp.train.config import PPOConfig
from ballooncomp.train.ppo import PPO, Agent, Collector, flatten_observation, gae


def test_gae_by_hand_with_a_truncation_and_a_termination():
    # One environment, four steps: step 1 is truncated (bootstrap from its final state, cut the
    # recursion), step 3 terminated (no bootstrap).
    rewards = np.array([[0.0], [0.0], [0.0], [1.0]])
    values = np.array([[0.5], [0.4], [0.3], [0.2]])
    next_values = np.array([[0.4], [0.9], [0.2], [0.7]])  # step 1: V(final obs) = 0.9
    terminated = np.array([[0.0], [0.0], [0.0], [1.0]])
    ended = np.array([[0.0], [1.0], [0.0], [1.0]])
    gamma, lam = 0.9, 0.5
    advantages, returns = gae(rewards, values, next_values, terminated, ended, gamma, lam)
    delta3 = 1.0 - 0.2  # terminated: no γV
    delta2 = 0.0 + 0.9 * 0.2 - 0.3
    delta1 = 0.0 + 0.9 * 0.9 - 0.4  # truncated: bootstraps on V(final) = 0.9
    delta0 = 0.0 + 0.9 * 0.4 - 0.5
    expected = [delta0 + gamma * lam * delta1, delta1, delta2 + gamma * lam * delta3, delta3]
    assert advantages[:, 0] == pytest.approx(expected)
    assert returns[:, 0] == pytest.approx(np.array(expected) + values[:, 0])


def test_one_adam_over_the_flat_buffer_equals_one_adam_per_network():
    torch.manual_seed(0)
    agent = Agent(12, 2, (8, 4), orthogonal=False)
    reference = Agent(12, 2, (8, 4), orthogonal=False)
    reference.load_state_dict(agent.state_dict())
    learner = PPO(agent, PPOConfig(hidden=(8, 4), learning_rate=0.01))
    per_network = [
        torch.optim.Adam(p, lr=0.01)
        for p in (list(reference.parameters())[::2], list(reference.parameters())[1::2])
    ]
    for _ in range(20):
        observations = torch.randn(16, 12)
        for model in (agent, reference):
            logits, values = model(observations)
            loss = logits.square().mean() + values.square().mean()
            if model is agent:
                learner.gradient.zero_()
                loss.backward()
                learner.optimizer.step()
            else:
                for optimizer in per_network:
                    optimizer.zero_grad()
                loss.backward()
                for optimizer in per_network:
                    optimizer.step()
    for key, value in reference.state_dict().items():
        assert torch.allclose(agent.state_dict()[key], value, atol=1e-6), key


def test_numpy_policy_is_the_actor():
    agent = Agent(67, 2, (128, 64, 32), orthogonal=False)
    observations = torch.randn(10, 67)
    logits, _ = agent(observations)
    assert np.allclose(
        agent.numpy_policy().logits(observations.numpy()), logits.detach().numpy(), atol=1e-5
    )


def test_actor_and_critic_share_no_weights():
    agent = Agent(67, 2, (16, 8), orthogonal=True)
    observations = torch.randn(4, 67)
    logits, _values = agent(observations)
    logits.sum().backward()  # the actor's loss reaches no critic weight
    assert agent.critic_head.weight.grad is None or not agent.critic_head.weight.grad.any()
    for weight in agent.weights_:
        assert not weight.grad[1].any() and weight.grad[0].any()


def test_an_update_moves_the_policy_and_keeps_the_views():
    scenario = ballooncomp.load_scenario("paper", vertical_speed=0.25)
    agent = Agent(67, 2, (32, 32), orthogonal=False)
    learner = PPO(
        agent, PPOConfig(steps_per_iteration=200, epochs=2, minibatch_size=50, hidden=(32, 32))
    )
    before = agent.weights()
    collector = Collector(BalloonVectorEnv(1, scenario, autoreset_mode="disabled"), seed=0)
    rollout = collector.collect(agent.numpy_policy(), 200, np.random.default_rng(0))
    stats = learner.update(rollout, np.random.default_rng(0))
    assert set(stats) == {"policy_loss", "value_loss", "clip_fraction", "entropy"}
    after = agent.weights()
    assert any(not torch.equal(before[k], after[k]) for k in before)
    assert agent.weights_[0].data_ptr() == learner.parameters.data_ptr()  # still views


def test_collector_carries_episodes_across_iterations():
    scenario = ballooncomp.load_scenario("paper")
    envs = BalloonVectorEnv(3, scenario, autoreset_mode="disabled")
    collector = Collector(envs, seed=0)
    policy = Agent(67, 2, (8,), orthogonal=False).numpy_policy()
    rng = np.random.default_rng(0)
    first = collector.collect(policy, 30, rng)
    second = collector.collect(policy, 30, rng)
    assert first.observations.shape == (10, 3, 67)
    # The rollout's next observations continue into the next rollout's observations.
    assert np.array_equal(
        second.observations[0][~first.ended[-1].astype(bool)],
        first.next_observations[-1][~first.ended[-1].astype(bool)],
    )
    assert flatten_observation(envs.reset(seed=0)[0]).shape == (3, 67)


@pytest.mark.parametrize("entropy_coef", [0.0, 0.05])
@pytest.mark.parametrize("hidden", [(128, 64, 32), (16,), (8, 8)])
def test_hand_written_gradients_equal_autograd(entropy_coef, hidden):
    import torch.nn.functional as F

    from ballooncomp.train.gradients import ppo_loss_and_gradients

    torch.manual_seed(1)
    agent = Agent(67, 3, hidden, orthogonal=True)
    observations = torch.randn(32, 67)
    actions = torch.randint(0, 3, (32,))
    with torch.no_grad():
        logits, _ = agent(observations)
        # Old log-probabilities near the current ones, so that some ratios fall inside the
        # clip range and some outside.
        old = -F.cross_entropy(logits, actions, reduction="none") + 0.2 * torch.randn(32)
    advantages, returns, clip = torch.randn(32), torch.randn(32), 0.1
    ours = ppo_loss_and_gradients(
        agent, observations, actions, old, advantages, returns, clip, entropy_coef
    )

    logits, values = agent(observations)
    log_probs_all = torch.log_softmax(logits, -1)
    ratio = torch.exp(log_probs_all.gather(1, actions[:, None]).squeeze(1) - old)
    policy_loss = -torch.min(
        ratio * advantages, torch.clamp(ratio, 1 - clip, 1 + clip) * advantages
    ).mean()
    value_loss = F.mse_loss(values, returns)
    entropy = -(log_probs_all.exp() * log_probs_all).sum(-1).mean()
    (policy_loss + value_loss - entropy_coef * entropy).backward()
    assert torch.allclose(ours.policy_loss, policy_loss) and torch.allclose(
        ours.value_loss, value_loss
    )
    clipped = ((ratio - 1).abs() > clip).float().mean()
    assert 0 < clipped < 1  # both branches of the clipped objective were exercised
    for name, parameter in agent.named_parameters():
        assert torch.allclose(ours.gradients[name], parameter.grad, atol=1e-6), name
    assert (ours.entropy is None) == (entropy_coef == 0)
    if entropy_coef:
        assert torch.allclose(ours.entropy, entropy)

    # Into given tensors (the optimizer's flat buffer): the same values, in those tensors.
    slots = {name: torch.full_like(p, float("nan")) for name, p in agent.named_parameters()}
    into = ppo_loss_and_gradients(
        agent, observations, actions, old, advantages, returns, clip, entropy_coef, out=slots
    )
    for name, slot in slots.items():
        assert into.gradients[name] is slot
        assert torch.equal(slot, ours.gradients[name]), name


def test_adam_step_equals_the_optimizers_own_step():
    import copy

    from ballooncomp.train.ppo import adam_step, make_adam

    torch.manual_seed(0)
    ours, theirs = (torch.nn.Parameter(torch.randn(1000)) for _ in range(2))
    theirs.data.copy_(ours.data)
    ours_adam, their_adam = make_adam(ours, 1e-3), make_adam(theirs, 1e-3)
    for step in range(5):
        gradient = torch.randn(1000)
        ours.grad, theirs.grad = gradient.clone(), gradient.clone()
        adam_step(ours_adam)
        their_adam.step()
        assert torch.equal(ours, theirs), step
        if step == 2:  # a resumed optimizer: its state loaded from a copy (as from a file)
            ours_adam.load_state_dict(copy.deepcopy(their_adam.state_dict()))
    assert float(ours_adam.state[ours]["step"]) == 5
