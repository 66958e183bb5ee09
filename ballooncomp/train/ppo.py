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
   or norm. The minibatch gradients are written out by hand (:mod:`ballooncomp.train.gradients`,
   held to autograd's by a test): for networks this small autograd's bookkeeping costs more
   than the arithmetic.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn
from torch.optim.adam import adam

from ballooncomp.train.config import PPOConfig
from ballooncomp.train.gradients import ppo_loss_and_gradients


def flatten_observation(observation: dict[str, np.ndarray]) -> np.ndarray:
    """A batch of Dict observations (E, ...) as float32 rows (E, D), keys in their order."""
    parts = [value.reshape(len(value), -1) for value in observation.values()]
    return np.concatenate(parts, axis=1, dtype=np.float32)


class Agent(nn.Module):
    """Actor and critic for a discrete action space: two MLPs, no weights shared.

    Both have the same hidden layers (ReLU), so their weights are stored stacked, index 0 the
    actor's and 1 the critic's, and one batched matmul per layer evaluates both networks; their
    heads are separate (logits for the actor, one value for the critic). The networks stay
    independent: nothing mixes the two halves. (Evaluating them together halves the autograd
    work of an update, most of its cost for networks this small.)
    """

    def __init__(
        self, observation_size: int, num_actions: int, hidden: tuple[int, ...], orthogonal: bool
    ) -> None:
        super().__init__()
        self.observation_size, self.num_actions = observation_size, num_actions
        self.hidden = tuple(hidden)
        sizes = [observation_size, *self.hidden]
        self.weights_ = nn.ParameterList(
            nn.Parameter(torch.empty(2, size_in, size_out))
            for size_in, size_out in itertools.pairwise(sizes)
        )
        self.biases = nn.ParameterList(
            nn.Parameter(torch.empty(2, 1, size)) for size in self.hidden
        )
        self.actor_head = nn.Linear(self.hidden[-1], num_actions)
        self.critic_head = nn.Linear(self.hidden[-1], 1)
        for weight, bias in zip(self.weights_, self.biases, strict=True):
            for network in range(2):  # each network's layer as nn.Linear would be, (out, in)
                layer = weight.data[network].T
                if orthogonal:
                    nn.init.orthogonal_(layer, np.sqrt(2))
                    nn.init.zeros_(bias.data[network])
                else:  # nn.Linear's default: U(±1/sqrt(fan_in)) for weights and biases
                    bound = 1 / np.sqrt(layer.shape[1])
                    nn.init.uniform_(layer, -bound, bound)
                    nn.init.uniform_(bias.data[network], -bound, bound)
        if orthogonal:
            for head, gain in ((self.actor_head, 0.01), (self.critic_head, 1.0)):
                nn.init.orthogonal_(head.weight, gain)
                nn.init.zeros_(head.bias)
        # (weight, bias) per layer as a plain list: slicing a ParameterList costs more than
        # the layer's maths.
        self._layers = list(zip(self.weights_, self.biases, strict=True))

    def forward(self, observations: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Logits (B, A) and values (B,) for flat observations (B, D)."""
        (first_weight, first_bias), *rest = self._layers
        hidden = torch.relu(torch.matmul(observations, first_weight) + first_bias)
        for weight, bias in rest:
            hidden = torch.relu(torch.baddbmm(bias, hidden, weight))
        actor, critic = self.actor_head, self.critic_head
        return (
            F.linear(hidden[0], actor.weight, actor.bias),
            F.linear(hidden[1], critic.weight, critic.bias).squeeze(-1),
        )

    def weights(self) -> dict[str, torch.Tensor]:
        """A copy of the state dict, detached from any shared buffer."""
        return {key: value.detach().clone() for key, value in self.state_dict().items()}

    def spec(self) -> dict[str, Any]:
        """What it takes to rebuild this agent (plain data: loads with weights_only=True)."""
        return {
            "observation_size": self.observation_size,
            "num_actions": self.num_actions,
            "hidden": list(self.hidden),
        }

    def numpy_policy(self) -> NumpyPolicy:
        """A numpy copy of the actor, for fast acting; refresh it after every update."""
        layers = [
            (weight.detach()[0].cpu().numpy().copy(), bias.detach()[0, 0].cpu().numpy().copy())
            for weight, bias in zip(self.weights_, self.biases, strict=True)
        ]
        head = self.actor_head
        layers.append(
            (head.weight.detach().cpu().numpy().T.copy(), head.bias.detach().cpu().numpy().copy())
        )
        return NumpyPolicy(layers)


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
    valid: np.ndarray  # (T, E) the slot was flying at the step's start: a real transition
    episodes: list[tuple[float, int, int]] = field(default_factory=list)  # reward, steps, row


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
            valid=np.ones((rows, count), dtype=bool),
        )
        for row in range(rows):
            actions = policy.act(self.observation, rng)
            observation, reward, terminated, truncated, info = self.envs.step(actions)
            flat = flatten_observation(observation)
            # Slots that were not flying (a multi-balloon world's finished balloons, waiting for
            # the others) are no transitions: ended, so that GAE does not run through them.
            active = info.get("active")
            ended = terminated | truncated if active is None else terminated | truncated | ~active
            rollout.observations[row] = self.observation
            rollout.actions[row] = actions
            rollout.rewards[row] = reward
            rollout.next_observations[row] = flat
            rollout.terminated[row] = terminated
            rollout.ended[row] = ended
            if active is not None:
                rollout.valid[row] = active
            self.episode_reward += reward
            # a waiting slot's steps belong to no episode (not to its next one either)
            self.episode_steps += 1 if active is None else active
            finished = terminated | truncated
            if finished.any():
                done = np.flatnonzero(finished)
                rewards, lengths = (
                    self.episode_reward[done].tolist(),
                    self.episode_steps[done].tolist(),
                )
                rollout.episodes += [(r, n, row) for r, n in zip(rewards, lengths, strict=True)]
                self.episode_reward[done] = 0.0
                self.episode_steps[done] = 0
                fresh, _ = self.envs.reset(options={"reset_mask": finished})
                flat = flatten_observation(fresh)
            self.observation = flat
        return rollout


def _actor_part(agent: Agent, name: str, parameter: torch.Tensor) -> torch.Tensor:
    """A bool mask of ``parameter``'s elements that belong to the actor."""
    if name.startswith("actor_head"):
        return torch.ones_like(parameter, dtype=torch.bool)
    if name.startswith("critic_head"):
        return torch.zeros_like(parameter, dtype=torch.bool)
    mask = torch.zeros_like(parameter, dtype=torch.bool)
    mask[0] = True  # stacked layers: index 0 is the actor
    return mask


def make_adam(parameters: nn.Parameter, learning_rate: float) -> torch.optim.Adam:
    """Adam, with the fused kernel where this torch has it (several times faster on the CPU)."""
    try:
        return torch.optim.Adam([parameters], lr=learning_rate, fused=True)
    except (RuntimeError, TypeError):
        return torch.optim.Adam([parameters], lr=learning_rate)


@torch.no_grad()
def adam_step(optimizer: torch.optim.Adam) -> None:
    """One step of ``optimizer``, which holds one parameter, through torch's functional Adam.

    The same kernel with the same arguments as ``optimizer.step()``, without the method's
    per-call bookkeeping (hooks, profiling, state set-up): for one tensor of 38,000 floats that
    bookkeeping costs more than the kernel (here a step took 134 µs that way, 77 µs this way,
    in the update's loop). The optimizer keeps the state, so it saves and loads as usual.
    """
    group = optimizer.param_groups[0]
    (parameter,) = group["params"]
    state = optimizer.state.get(parameter)
    if not state:  # the first step sets the state up
        optimizer.step()
        return
    beta1, beta2 = group["betas"]
    adam(
        [parameter],
        [parameter.grad],
        [state["exp_avg"]],
        [state["exp_avg_sq"]],
        [],
        [state["step"]],
        foreach=group["foreach"],
        fused=group["fused"],
        capturable=group["capturable"],
        differentiable=group["differentiable"],
        decoupled_weight_decay=group.get("decoupled_weight_decay", False),
        amsgrad=group["amsgrad"],
        beta1=beta1,
        beta2=beta2,
        lr=group["lr"],
        weight_decay=group["weight_decay"],
        eps=group["eps"],
        maximize=group["maximize"],
    )


class PPO:
    """The learner: an agent, its optimizer, and the update.

    Both networks' parameters (and gradients) live in one flat buffer, the parameters being
    views of it, and Adam steps that buffer. Adam works element by element,
    so this is the same as one Adam per network, as the paper has it, with one step per
    minibatch instead of one per parameter tensor: for networks this small, per-call overhead
    is most of the cost.
    """

    def __init__(self, agent: Agent, config: PPOConfig, device: str = "cpu") -> None:
        self.agent = agent.to(device)
        self.config = config
        self.device = device
        parameters = list(agent.parameters())
        flat = torch.cat([p.detach().reshape(-1) for p in parameters])
        self.gradient = torch.zeros_like(flat)
        offset = 0
        for parameter in parameters:
            size = parameter.numel()
            parameter.data = flat[offset : offset + size].view_as(parameter)
            parameter.grad = self.gradient[offset : offset + size].view_as(parameter)
            offset += size
        # Which elements of the flat buffer are the actor's and which the critic's (stacked
        # layers hold both, index 0 the actor's): for clipping each network's gradient norm.
        self.actor_mask = torch.cat(
            [_actor_part(agent, name, p).reshape(-1) for name, p in agent.named_parameters()]
        )
        self.parameters = nn.Parameter(flat)
        self.parameters.grad = self.gradient
        self._gradient_views = {name: p.grad for name, p in agent.named_parameters()}
        self.optimizer = make_adam(self.parameters, config.learning_rate)

    def _clip_gradients(self) -> None:
        config = self.config
        if config.grad_clip_value is not None:
            self.gradient.clamp_(-config.grad_clip_value, config.grad_clip_value)
        if config.grad_clip_norm is not None:
            for mask in (self.actor_mask, ~self.actor_mask):
                norm = torch.linalg.vector_norm(self.gradient[mask])
                scale = torch.clamp(config.grad_clip_norm / (norm + 1e-6), max=1.0)
                self.gradient.mul_(torch.where(mask, scale, 1.0))

    def update(self, rollout: Rollout, rng: np.random.Generator) -> dict[str, float]:
        config, agent = self.config, self.agent
        with torch.no_grad():
            observations = torch.from_numpy(
                rollout.observations.reshape(-1, rollout.observations.shape[-1])
            ).to(self.device)
            nexts = torch.from_numpy(rollout.next_observations.reshape(observations.shape)).to(
                self.device
            )
            logits, values = agent(observations)
            _, next_values = agent(nexts)
            actions = torch.from_numpy(rollout.actions.reshape(-1)).to(self.device)
            old_log_probs = -F.cross_entropy(logits, actions, reduction="none")
        shape = rollout.rewards.shape
        advantages, returns = gae(
            rollout.rewards,
            values.cpu().numpy().reshape(shape),
            next_values.cpu().numpy().reshape(shape),
            rollout.terminated,
            rollout.ended,
            config.gamma,
            config.gae_lambda,
        )
        advantages_t = torch.from_numpy(advantages.reshape(-1).astype(np.float32)).to(self.device)
        returns_t = torch.from_numpy(returns.reshape(-1).astype(np.float32)).to(self.device)
        real = rollout.valid.reshape(-1)
        if not real.all():  # learn from real transitions only
            keep = torch.from_numpy(np.flatnonzero(real)).to(self.device)
            observations, actions, old_log_probs = (
                observations[keep],
                actions[keep],
                old_log_probs[keep],
            )
            advantages_t, returns_t = advantages_t[keep], returns_t[keep]
        count = len(advantages_t)
        policy_losses, value_losses, entropies = [], [], []
        for _ in range(config.epochs):
            # One gather per epoch; the minibatches are then slices (views) of it.
            order = torch.from_numpy(rng.permutation(count)).to(self.device)
            epoch = [
                t[order] for t in (observations, actions, old_log_probs, advantages_t, returns_t)
            ]
            for start in range(0, count, config.minibatch_size):
                part = slice(start, start + config.minibatch_size)
                batch_obs, batch_actions, batch_old, advantage, batch_returns = (
                    t[part] for t in epoch
                )
                if config.normalize_advantages and len(advantage) > 1:
                    advantage = (advantage - advantage.mean()) / (advantage.std() + 1e-8)
                loss = ppo_loss_and_gradients(
                    agent,
                    batch_obs,
                    batch_actions,
                    batch_old,
                    advantage,
                    batch_returns,
                    config.clip,
                    config.entropy_coef,
                    out=self._gradient_views,  # straight into the flat buffer Adam steps
                )
                self._clip_gradients()
                adam_step(self.optimizer)
                policy_losses.append(loss.policy_loss)
                value_losses.append(loss.value_loss)
                if loss.entropy is not None:  # computed when the loss weighs it
                    entropies.append(loss.entropy)
        with torch.no_grad():  # how far the update moved the policy, over all samples
            logits, _ = agent(observations)
            ratio = torch.exp(-F.cross_entropy(logits, actions, reduction="none") - old_log_probs)
            clip_fraction = float(((ratio - 1).abs() > config.clip).float().mean())
        return {
            "policy_loss": float(torch.stack(policy_losses).mean()),
            "value_loss": float(torch.stack(value_losses).mean()),
            "clip_fraction": clip_fraction,
            "entropy": float(torch.stack(entropies).mean()) if entropies else 0.0,
        }
