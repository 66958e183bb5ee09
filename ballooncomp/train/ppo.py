"""PPO with clipping, separate actor and critic (the paper's Algorithm 1), readable top to bottom.

1. **Networks**: actor and critic, obs → hidden layers (ReLU) → logits / value; no sharing.
2. **Acting**: during collection and tests the actor runs as a numpy copy of its weights, which
   for small batches is an order of magnitude cheaper than a torch call per step. The update
   recomputes log-probabilities in torch, so the maths of the update is torch's alone.
3. **Rollout**: ``steps_per_iteration`` steps from the native vector env (no per-env loop);
   finished environments are reset in place (autoreset off), so every stored step is a real
   transition and the true next observation of a truncated episode is at hand.
4. **GAE** (:func:`gae`): bootstraps on truncation, not on termination.
5. **Update**: epochs × shuffled minibatches; clipped surrogate for the actor, squared error for
   the critic, optional entropy bonus and advantage normalisation, gradient clipping by value
   or norm.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from torch import nn

from ballooncomp.train.config import PPOConfig


def flatten_observation(observation: dict[str, np.ndarray]) -> np.ndarray:
    """A batch of Dict observations (E, ...) as float32 rows (E, D), keys in their order."""
    parts = [value.reshape(len(value), -1) for value in observation.values()]
    return np.concatenate(parts, axis=1, dtype=np.float32)


def mlp(
    inputs: int, hidden: tuple[int, ...], outputs: int, orthogonal: bool, head_gain: float
) -> nn.Sequential:
    layers: list[nn.Module] = []
    sizes = [inputs, *hidden]
    for size_in, size_out in itertools.pairwise(sizes):
        layers += [nn.Linear(size_in, size_out), nn.ReLU()]
    layers.append(nn.Linear(sizes[-1], outputs))
    if orthogonal:
        linears = [layer for layer in layers if isinstance(layer, nn.Linear)]
        for number, layer in enumerate(linears):
            gain = head_gain if number == len(linears) - 1 else np.sqrt(2)
            nn.init.orthogonal_(layer.weight, gain)
            nn.init.zeros_(layer.bias)
    return nn.Sequential(*layers)


class Agent(nn.Module):
    """Actor and critic for a discrete action space."""

    def __init__(
        self, observation_size: int, num_actions: int, hidden: tuple[int, ...], orthogonal: bool
    ) -> None:
        super().__init__()
        self.observation_size, self.num_actions, self.hidden = (
            observation_size,
            num_actions,
            tuple(hidden),
        )
        self.actor = mlp(observation_size, self.hidden, num_actions, orthogonal, head_gain=0.01)
        self.critic = mlp(observation_size, self.hidden, 1, orthogonal, head_gain=1.0)

    def weights(self) -> dict[str, dict[str, torch.Tensor]]:
        """Copies of both networks' state dicts (detached from any shared buffer)."""
        return {
            "actor": {k: v.detach().clone() for k, v in self.actor.state_dict().items()},
            "critic": {k: v.detach().clone() for k, v in self.critic.state_dict().items()},
        }

    def spec(self) -> dict[str, Any]:
        """What it takes to rebuild this agent (plain data: loads with weights_only=True)."""
        return {
            "observation_size": self.observation_size,
            "num_actions": self.num_actions,
            "hidden": list(self.hidden),
        }

    def numpy_policy(self) -> NumpyPolicy:
        """A numpy copy of the actor, for fast acting; refresh it after every update."""
        linears = [layer for layer in self.actor if isinstance(layer, nn.Linear)]
        return NumpyPolicy(
            [
                (
                    layer.weight.detach().cpu().numpy().T.copy(),
                    layer.bias.detach().cpu().numpy().copy(),
                )
                for layer in linears
            ]
        )


@dataclass
class NumpyPolicy:
    """The actor's forward pass in numpy (float32): logits for a batch of flat observations."""

    layers: list[tuple[np.ndarray, np.ndarray]]

    def logits(self, flat: np.ndarray) -> np.ndarray:
        x = flat
        for weight, bias in self.layers[:-1]:
            x = x @ weight
            x += bias
            np.maximum(x, 0.0, out=x)
        weight, bias = self.layers[-1]
        return x @ weight + bias

    def act(
        self, flat: np.ndarray, rng: np.random.Generator | None, greedy: bool = False
    ) -> np.ndarray:
        """Sampled actions (or the most likely ones when ``greedy``), shape (E,)."""
        logits = self.logits(flat)
        if greedy:
            return logits.argmax(axis=1)
        # Inverse-CDF sampling: one uniform per environment.
        logits = logits - logits.max(axis=1, keepdims=True)
        probabilities = np.exp(logits)
        cumulative = np.cumsum(probabilities, axis=1)
        draws = rng.random(len(flat))[:, None] * cumulative[:, -1:]
        return np.minimum((cumulative < draws).sum(axis=1), probabilities.shape[1] - 1)


def gae(
    rewards: np.ndarray,
    values: np.ndarray,
    next_values: np.ndarray,
    terminated: np.ndarray,
    ended: np.ndarray,
    gamma: float,
    lam: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Generalised advantage estimates and returns, arrays shaped (T, E).

    ``next_values[t]`` is V of the state reached at step t (for a truncated episode: its last
    observation). A terminated step does not bootstrap (its next value counts 0); any ended
    step (terminated or truncated) cuts the λ-recursion, since the next stored step belongs
    to a new episode.
    """
    delta = rewards + gamma * next_values * (1.0 - terminated) - values
    advantages = np.zeros_like(delta)
    running = np.zeros(delta.shape[1:], dtype=delta.dtype)
    for t in range(len(delta) - 1, -1, -1):
        running = delta[t] + gamma * lam * (1.0 - ended[t]) * running
        advantages[t] = running
    return advantages, advantages + values


@dataclass
class Rollout:
    """One iteration's samples, (T, E, ...), and the finished training episodes in it."""

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_observations: np.ndarray
    terminated: np.ndarray
    ended: np.ndarray
    episodes: list[tuple[float, int]] = field(default_factory=list)  # (reward, steps)


class Collector:
    """Steps a vector env with autoreset off, carrying episodes across iterations."""

    def __init__(self, envs: Any, seed: int) -> None:
        self.envs = envs
        observation, _ = envs.reset(seed=seed)
        self.observation = flatten_observation(observation)
        self.episode_reward = np.zeros(envs.num_envs)
        self.episode_steps = np.zeros(envs.num_envs, dtype=np.int64)

    def collect(self, policy: NumpyPolicy, steps: int, rng: np.random.Generator) -> Rollout:
        count = self.envs.num_envs
        rows = steps // count
        size = self.observation.shape[1]
        rollout = Rollout(
            observations=np.empty((rows, count, size), dtype=np.float32),
            actions=np.empty((rows, count), dtype=np.int64),
            rewards=np.empty((rows, count)),
            next_observations=np.empty((rows, count, size), dtype=np.float32),
            terminated=np.empty((rows, count)),
            ended=np.empty((rows, count)),
        )
        for row in range(rows):
            actions = policy.act(self.observation, rng)
            observation, reward, terminated, truncated, _ = self.envs.step(actions)
            flat = flatten_observation(observation)
            ended = terminated | truncated
            rollout.observations[row] = self.observation
            rollout.actions[row] = actions
            rollout.rewards[row] = reward
            rollout.next_observations[row] = flat
            rollout.terminated[row] = terminated
            rollout.ended[row] = ended
            self.episode_reward += reward
            self.episode_steps += 1
            if ended.any():
                done = np.flatnonzero(ended)
                rollout.episodes += list(
                    zip(
                        self.episode_reward[done].tolist(),
                        self.episode_steps[done].tolist(),
                        strict=True,
                    )
                )
                self.episode_reward[done] = 0.0
                self.episode_steps[done] = 0
                fresh, _ = self.envs.reset(options={"reset_mask": ended})
                flat = flatten_observation(fresh)
            self.observation = flat
        return rollout


def make_adam(parameters: nn.Parameter, learning_rate: float) -> torch.optim.Adam:
    """Adam, with the fused kernel where this torch has it (several times faster on the CPU)."""
    try:
        return torch.optim.Adam([parameters], lr=learning_rate, fused=True)
    except (RuntimeError, TypeError):
        return torch.optim.Adam([parameters], lr=learning_rate)


class PPO:
    """The learner: an agent, its optimizer, and the update.

    Both networks' parameters (and gradients) live in one flat buffer, the parameters being
    views of it, and Adam steps that buffer. Adam works element by element, so this is the
    same as one Adam per network, as the paper has it, with one step per minibatch instead of
    one per parameter tensor: the small networks here make that overhead most of the cost.
    """

    def __init__(self, agent: Agent, config: PPOConfig, device: str = "cpu") -> None:
        self.agent = agent.to(device)
        self.config = config
        self.device = device
        actor, critic = list(agent.actor.parameters()), list(agent.critic.parameters())
        flat = torch.cat([p.detach().reshape(-1) for p in actor + critic])
        self.gradient = torch.zeros_like(flat)
        offset = 0
        for parameter in actor + critic:
            size = parameter.numel()
            parameter.data = flat[offset : offset + size].view_as(parameter)
            parameter.grad = self.gradient[offset : offset + size].view_as(parameter)
            offset += size
        self.actor_size = sum(p.numel() for p in actor)
        self.parameters = nn.Parameter(flat)
        self.parameters.grad = self.gradient
        self.optimizer = make_adam(self.parameters, config.learning_rate)

    def _clip_gradients(self) -> None:
        config = self.config
        if config.grad_clip_value is not None:
            self.gradient.clamp_(-config.grad_clip_value, config.grad_clip_value)
        if config.grad_clip_norm is not None:
            for part in (self.gradient[: self.actor_size], self.gradient[self.actor_size :]):
                norm = torch.linalg.vector_norm(part)
                part.mul_(torch.clamp(config.grad_clip_norm / (norm + 1e-6), max=1.0))

    def update(self, rollout: Rollout, rng: np.random.Generator) -> dict[str, float]:
        config, agent = self.config, self.agent
        with torch.no_grad():
            observations = torch.from_numpy(
                rollout.observations.reshape(-1, rollout.observations.shape[-1])
            ).to(self.device)
            nexts = torch.from_numpy(rollout.next_observations.reshape(observations.shape)).to(
                self.device
            )
            values = (
                agent.critic(observations).squeeze(-1).cpu().numpy().reshape(rollout.rewards.shape)
            )
            next_values = (
                agent.critic(nexts).squeeze(-1).cpu().numpy().reshape(rollout.rewards.shape)
            )
            actions = torch.from_numpy(rollout.actions.reshape(-1)).to(self.device)
            old_log_probs = (
                torch.log_softmax(agent.actor(observations), dim=-1)
                .gather(1, actions[:, None])
                .squeeze(1)
            )
        advantages, returns = gae(
            rollout.rewards,
            values,
            next_values,
            rollout.terminated,
            rollout.ended,
            config.gamma,
            config.gae_lambda,
        )
        advantages_t = torch.from_numpy(advantages.reshape(-1).astype(np.float32)).to(self.device)
        returns_t = torch.from_numpy(returns.reshape(-1).astype(np.float32)).to(self.device)
        count = len(advantages_t)
        clip_fractions, policy_losses, value_losses, entropies = [], [], [], []
        for _ in range(config.epochs):
            order = torch.from_numpy(rng.permutation(count)).to(self.device)
            for start in range(0, count, config.minibatch_size):
                batch = order[start : start + config.minibatch_size]
                logits = agent.actor(observations[batch])
                log_probs_all = torch.log_softmax(logits, dim=-1)
                log_probs = log_probs_all.gather(1, actions[batch, None]).squeeze(1)
                advantage = advantages_t[batch]
                if config.normalize_advantages and len(batch) > 1:
                    advantage = (advantage - advantage.mean()) / (advantage.std() + 1e-8)
                ratio = torch.exp(log_probs - old_log_probs[batch])
                clipped = torch.clamp(ratio, 1 - config.clip, 1 + config.clip)
                policy_loss = -torch.min(ratio * advantage, clipped * advantage).mean()
                value_loss = (
                    (agent.critic(observations[batch]).squeeze(-1) - returns_t[batch]) ** 2
                ).mean()
                loss = (
                    policy_loss + value_loss
                )  # disjoint parameters: the same as two backward passes
                if config.entropy_coef:
                    entropy = -(log_probs_all.exp() * log_probs_all).sum(-1).mean()
                    loss = loss - config.entropy_coef * entropy
                    entropies.append(entropy.detach())
                self.gradient.zero_()  # in place: the parameters' .grad are views of it
                loss.backward()
                self._clip_gradients()
                self.optimizer.step()
                with torch.no_grad():
                    policy_losses.append(policy_loss.detach())
                    value_losses.append(value_loss.detach())
                    clip_fractions.append(((ratio - 1).abs() > config.clip).float().mean())
        return {
            "policy_loss": float(torch.stack(policy_losses).mean()),
            "value_loss": float(torch.stack(value_losses).mean()),
            "clip_fraction": float(torch.stack(clip_fractions).mean()),
            "entropy": float(torch.stack(entropies).mean()) if entropies else 0.0,
        }
