"""PPO with clipping, separate actor and critic (the paper's Algorithm 1), read top to bottom.

1. **Networks** (:mod:`ballooncomp.train.networks`): the agent, an actor and a critic of a
   registered network (``mlp``, the paper's; ``gru``, recurrent; or a plug-in's), its head a
   factorised categorical. The update is autograd's, whatever the network.
2. **Acting** (:mod:`ballooncomp.train.acting`): during collection and tests the actor runs as
   a :class:`~ballooncomp.train.acting.Policy` (a numpy copy of a plain MLP, else torch).
3. **Rollout** (:class:`Collector`): ``steps_per_iteration`` steps of a
   :class:`~ballooncomp.envs.rollout.Rollout` over E environments × N balloons; episodes run on
   across iterations, and a truncated episode's true last observation is at hand for its bootstrap.
   A recurrent network's memory at each step is stored with the samples.
4. **GAE** (:func:`gae`): bootstraps on truncation, not on termination.
5. **Update** (:meth:`PPO.update`): epochs × shuffled minibatches; clipped surrogate for the
   actor, squared error for the critic, optional entropy bonus and advantage normalisation,
   gradient clipping by value or by each network's norm; one Adam over both networks, which
   is element for element one Adam per network, as the paper has it. A recurrent network learns
   from minibatches of whole sequences (:func:`sequence_length` steps of one slot each), each
   unrolled from the memory stored for its first step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from torch import nn

from ballooncomp.core.errors import UserError
from ballooncomp.envs.rollout import Rollout, RolloutStep
from ballooncomp.envs.simulator import Simulator
from ballooncomp.train.acting import AgentPilot, Policy
from ballooncomp.train.config import PPOConfig
from ballooncomp.train.explore import CountBonus
from ballooncomp.train.networks import Agent
from ballooncomp.world import copy_into


# ------------------------------------------------------------------------------ GAE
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


# ------------------------------------------------------------------------ collection
@dataclass
class Samples:
    """One iteration's samples, (T, B, ...) for B slots, and the training episodes that ended."""

    observations: np.ndarray
    actions: np.ndarray  # (T, B, K) the K parts of each action
    rewards: np.ndarray
    next_observations: np.ndarray
    terminated: np.ndarray
    ended: np.ndarray
    valid: np.ndarray  # (T, B) the slot was flying at the step's start: a real transition
    #: a recurrent network's memory each step started from (cleared where an episode started),
    #: (T, B, H), and where episodes started, (T, B); None for a feedforward network
    memory: np.ndarray | None = None
    starts: np.ndarray | None = None
    episodes: list[tuple[float, int, int, bool]] = field(default_factory=list)
    """(reward, steps, row, success) of each training episode that ended, in order."""

    def first(self, rows: int) -> Samples:
        """The samples of the first ``rows`` rows (views)."""
        cut = {
            name: None if array is None else array[:rows]
            for name, array in vars(self).items()
            if name != "episodes"
        }
        return Samples(**cut, episodes=self.episodes)

    def grown(self, rows: int) -> Samples:
        """These samples with room for ``rows`` rows, the rows filled so far kept."""

        def grow(array: np.ndarray | None) -> np.ndarray | None:
            if array is None:
                return None
            bigger = np.empty((rows, *array.shape[1:]), dtype=array.dtype)
            bigger[: len(array)] = array
            return bigger

        arrays = {name: grow(array) for name, array in vars(self).items() if name != "episodes"}
        return Samples(**arrays, episodes=self.episodes)


#: how many times its rows an iteration's collection may grow where a guide flies most steps
#: (past it, the guide ends nearly every flight before handing over: an error, not a hang)
MOST_GUIDED_GROWTH = 64


class Collector:
    """Collects PPO's samples from a rollout of E environments × N balloons (one policy flies
    every balloon), carrying episodes across iterations; a recurrent network's memory of each
    slot is carried with them (``memory_size`` floats).

    An iteration holds ``steps`` real transitions, not ``steps`` slot-steps: a balloon whose
    flight ended waits, frozen, for the last of its world, and its waiting steps are no
    transitions. Counting slot-steps, an iteration of eight balloons in one world could hold a
    few dozen transitions of the one balloon still flying, and PPO's epochs over so small a
    batch tear the policy apart (docs/multi-agent.md measures it). So the rollout runs whole
    ``block``s of rows (:func:`collection_block`: for a recurrent network a length that
    divides one balloon per world's iteration, so that its sequences cut the rows evenly)
    until it holds at least ``steps``; with one balloon per world every slot-step is real, and
    an iteration is exactly ``steps / E`` steps of every environment, as before. The steps a
    scenario's guide flies (:class:`~ballooncomp.scenario.models.GuideConfig`) are no
    transitions of the pilot's either: they are flown, not learned from, nor counted.
    """

    def __init__(
        self,
        sim: Simulator,
        seed: int,
        bonus: CountBonus | None = None,
        memory_size: int = 0,
        block: int = 1,
    ) -> None:
        self.pilot = AgentPilot(None)  # its policy is set at each collection
        self.rollout = Rollout(sim, self.pilot, seed=seed, record=False)
        #: an exploration bonus added to the rewards learned from (not to episode rewards)
        self.bonus = bonus
        self.memory_size = memory_size
        self.block = block
        if memory_size:
            slots = sim.num_envs * sim.num_balloons
            self.pilot.memory = np.zeros((slots, memory_size), np.float32)

    def state(self) -> tuple[dict[str, dict[str, np.ndarray]], list[dict]]:
        """The rollout's state, and a recurrent pilot's memory of each slot."""
        arrays, rngs = self.rollout.state()
        if self.memory_size:
            arrays["pilot"] = {"memory": self.pilot.memory.copy()}
        return arrays, rngs

    def restore(self, arrays: dict[str, dict[str, np.ndarray]], rngs: list[dict]) -> None:
        """Put the collector where :meth:`state` was taken; a ValueError says what does not fit."""
        arrays = dict(arrays)
        pilot = arrays.pop("pilot", None)
        if self.memory_size:
            if not isinstance(pilot, dict) or "memory" not in pilot:
                raise ValueError("the collector's state lacks its pilot's memory")
            copy_into(self.pilot.memory, pilot["memory"], "pilot memory")
        self.rollout.restore(arrays, rngs)

    def collect(self, policy: Policy, steps: int, rng: np.random.Generator) -> Samples:
        """At least ``steps`` real transitions, in whole blocks of rows (see the class)."""
        rollout = self.rollout
        self.pilot.policy, rollout.rng = policy, rng
        count = rollout.sim.num_envs * rollout.sim.num_balloons
        size, parts = rollout.observation.shape[1], len(rollout.sim.actions.nvec)
        # Every world has a balloon flying at each step (it restarts when its last ends), so
        # a row holds at least E real transitions: this many rows suffice, unless a guide
        # flies some of them (then the rows grow as needed).
        blocks = -(-steps // (rollout.sim.num_envs * self.block))
        rows = blocks * self.block
        samples = Samples(
            observations=np.empty((rows, count, size), dtype=np.float32),
            actions=np.empty((rows, count, parts), dtype=np.int64),
            rewards=np.empty((rows, count)),
            next_observations=np.empty((rows, count, size), dtype=np.float32),
            terminated=np.empty((rows, count)),
            ended=np.empty((rows, count)),
            valid=np.empty((rows, count), dtype=bool),
        )
        if self.memory_size:
            samples.memory = np.empty((rows, count, self.memory_size), dtype=np.float32)
            samples.starts = np.empty((rows, count), dtype=bool)
        real = filled = 0
        while real < steps:
            if filled + self.block > len(samples.valid):
                if len(samples.valid) >= MOST_GUIDED_GROWTH * rows:
                    raise UserError(
                        f"the scenario's guide flies nearly every flight to its end: "
                        f"{real:,} of the pilot's steps in {filled:,} rows; give guide.share "
                        "(the curriculum's shares) a smaller value"
                    )
                samples = samples.grown(2 * len(samples.valid))
            for row in range(filled, filled + self.block):
                real += self._record(samples, row, rollout.step(), count, parts)
            filled += self.block
        return samples.first(filled)

    def _record(self, samples: Samples, row: int, step: RolloutStep, count: int, parts: int) -> int:
        """Store one step of every slot in ``row``; how many were real transitions."""
        if self.memory_size:
            samples.memory[row], samples.starts[row] = self.pilot.started
        outcome = step.outcome
        samples.observations[row] = step.observation
        samples.actions[row] = step.actions.reshape(count, parts)
        samples.rewards[row] = outcome.reward.reshape(-1)
        # The pilot's own transitions: not a waiting balloon's, nor a step the guide flew.
        own = step.active & ~step.guided
        if self.bonus is not None:
            samples.rewards[row] += self.bonus(step.next_positions, own)
        samples.next_observations[row] = step.next_observation
        samples.terminated[row] = outcome.terminated.reshape(-1)
        # Slots that were not flying (a finished balloon waiting for the others of its
        # world) or were flown by the guide are no transitions of the pilot's: ended, so that
        # GAE does not run through them.
        samples.ended[row] = (outcome.terminated | outcome.truncated).reshape(-1) | ~own
        samples.valid[row] = own
        samples.episodes += [(f.reward, f.steps, row, f.success) for f in step.flights]
        return int(own.sum())


# ---------------------------------------------------------------------------- update
def make_adam(parameters: Any, learning_rate: float) -> torch.optim.Adam:
    """Adam, with the fused kernel where this torch has it (several times faster on the CPU)."""
    try:
        return torch.optim.Adam(parameters, lr=learning_rate, fused=True)
    except (RuntimeError, TypeError):
        return torch.optim.Adam(parameters, lr=learning_rate)


class PPO:
    """The learner: an agent, its optimizer, and the update.

    Every parameter of the agent is a view of one flat buffer, and its gradient a view of
    another: Adam steps the one buffer, and clearing or clipping gradients is one operation,
    whatever the network (for networks this small, per-tensor overhead is most of an
    optimizer step). Adam works element by element, so this is the same as one Adam per
    network, as the paper has it (a test holds it to that).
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
        self.flat = nn.Parameter(flat)
        self.flat.grad = self.gradient
        self.optimizer = make_adam([self.flat], config.learning_rate)

    def load_optimizer(self, state: dict[str, Any]) -> None:
        """Adam's saved state (moments and step counts) for this learner's flat buffer."""
        self.optimizer.load_state_dict(state)
        moments = self.optimizer.state[self.flat]
        if moments.get("exp_avg") is None or moments["exp_avg"].shape != self.flat.shape:
            raise ValueError("the optimizer's state is for other parameters")

    def _clip_gradients(self) -> None:
        config, agent = self.config, self.agent
        if config.grad_clip_value is not None:
            self.gradient.clamp_(-config.grad_clip_value, config.grad_clip_value)
        if config.grad_clip_norm is not None:
            for network in (agent.actor, agent.critic):
                nn.utils.clip_grad_norm_(network.parameters(), config.grad_clip_norm)

    def _tensor(self, array: np.ndarray) -> torch.Tensor:
        return torch.from_numpy(np.ascontiguousarray(array)).to(self.device)

    def update(self, samples: Samples, rng: np.random.Generator) -> dict[str, float]:
        """Learn from one iteration's samples; the mean losses, the clip fraction, the entropy."""
        if self.agent.memory_size:
            return self._update_sequences(samples, rng)
        config, agent, tensor = self.config, self.agent, self._tensor
        size = samples.observations.shape[-1]
        observations = tensor(samples.observations.reshape(-1, size))
        actions = tensor(samples.actions.reshape(len(observations), -1))
        with torch.no_grad():
            logits, values = agent(observations)
            _, next_values = agent(tensor(samples.next_observations.reshape(-1, size)))
            old_log_probs, _ = agent.log_prob_and_entropy(logits, actions, entropy=False)
        advantages, returns = self._advantages(samples, values, next_values)
        real = np.flatnonzero(samples.valid.reshape(-1))  # learn from real transitions only
        data = [
            observations[tensor(real)],
            actions[tensor(real)],
            old_log_probs[tensor(real)],
            tensor(advantages.reshape(-1)[real].astype(np.float32)),
            tensor(returns.reshape(-1)[real].astype(np.float32)),
        ]
        losses: dict[str, list[torch.Tensor]] = {"policy": [], "value": [], "entropy": []}
        for _ in range(config.epochs):
            # One gather per epoch; the minibatches are then slices (views) of it.
            order = tensor(rng.permutation(len(real)))
            epoch = [t[order] for t in data]
            for start in range(0, len(real), config.minibatch_size):
                part = slice(start, start + config.minibatch_size)
                batch_obs, batch_actions, batch_old, advantage, batch_returns = (
                    t[part] for t in epoch
                )
                logits, values = agent(batch_obs)
                self._learn(
                    logits, values, batch_actions, batch_old, advantage, batch_returns, losses
                )
        with torch.no_grad():  # how far the update moved the policy, over all samples
            logits, _ = agent(data[0])
        return self._report(logits, data[1], data[2], losses)

    def _advantages(
        self, samples: Samples, values: torch.Tensor, next_values: torch.Tensor
    ) -> tuple[np.ndarray, np.ndarray]:
        shape = samples.rewards.shape
        return gae(
            samples.rewards,
            values.cpu().numpy().reshape(shape),
            next_values.cpu().numpy().reshape(shape),
            samples.terminated,
            samples.ended,
            self.config.gamma,
            self.config.gae_lambda,
        )

    def _learn(
        self,
        logits: torch.Tensor,
        values: torch.Tensor,
        actions: torch.Tensor,
        old_log_probs: torch.Tensor,
        advantage: torch.Tensor,
        returns: torch.Tensor,
        losses: dict[str, list[torch.Tensor]],
    ) -> None:
        """One gradient step on a minibatch: the clipped surrogate, the value loss and the
        entropy bonus, through autograd; the losses recorded in ``losses``."""
        config, agent = self.config, self.agent
        if config.normalize_advantages and len(advantage) > 1:
            advantage = (advantage - advantage.mean()) / (advantage.std() + 1e-8)
        weighed = config.entropy_coef > 0  # the entropy costs a backward pass of its own
        log_prob, entropy = agent.log_prob_and_entropy(logits, actions, weighed)
        ratio = torch.exp(log_prob - old_log_probs)
        clipped = torch.clamp(ratio, 1 - config.clip, 1 + config.clip)
        policy_loss = -torch.minimum(ratio * advantage, clipped * advantage).mean()
        value_loss = torch.square(values - returns).mean()
        loss = policy_loss + value_loss
        if weighed:
            entropy = entropy.mean()
            loss = loss - config.entropy_coef * entropy
            losses["entropy"].append(entropy.detach())
        self.gradient.zero_()
        loss.backward()
        self._clip_gradients()
        self.optimizer.step()
        losses["policy"].append(policy_loss.detach())
        losses["value"].append(value_loss.detach())

    @torch.no_grad()
    def _report(
        self,
        logits: torch.Tensor,
        actions: torch.Tensor,
        old_log_probs: torch.Tensor,
        losses: dict[str, list[torch.Tensor]],
    ) -> dict[str, float]:
        """The update's mean losses, and how far it moved the policy (``logits``: the updated
        policy's, over all samples)."""
        log_prob, entropy = self.agent.log_prob_and_entropy(logits, actions)
        entropies = losses["entropy"] or [entropy.mean()]
        clip_fraction = float(
            ((torch.exp(log_prob - old_log_probs) - 1).abs() > self.config.clip).float().mean()
        )
        return {
            "policy_loss": float(torch.stack(losses["policy"]).mean()),
            "value_loss": float(torch.stack(losses["value"]).mean()),
            "clip_fraction": clip_fraction,
            "entropy": float(torch.stack(entropies).mean()),
        }

    def _update_sequences(self, samples: Samples, rng: np.random.Generator) -> dict[str, float]:
        """A recurrent network's update: GAE from the whole iteration unrolled from its first
        stored memory (which reproduces the collection's), then epochs × minibatches of whole
        sequences, each unrolled from the memory stored for its first step."""
        config, agent, tensor = self.config, self.agent, self._tensor
        rows, slots, size = samples.observations.shape
        with torch.no_grad():
            logits, values, memories = agent.unroll(
                tensor(samples.observations),
                tensor(samples.memory[0]),
                tensor(samples.starts),
            )
            _, next_values, _ = agent.step(
                tensor(samples.next_observations.reshape(-1, size)),
                memories.reshape(rows * slots, -1),
            )
            old_log_probs, _ = agent.log_prob_and_entropy(
                logits.reshape(rows * slots, -1),
                tensor(samples.actions.reshape(rows * slots, -1)),
                entropy=False,
            )
        advantages, returns = self._advantages(samples, values, next_values)
        sequences = Sequences.of(
            samples,
            sequence_length(rows, config.minibatch_size),
            old_log_probs.cpu().numpy().reshape(rows, slots),
            advantages,
            returns,
            tensor,
        )
        per_batch = max(1, config.minibatch_size // sequences.length)
        losses: dict[str, list[torch.Tensor]] = {"policy": [], "value": [], "entropy": []}
        for _ in range(config.epochs):
            order = rng.permutation(sequences.count)
            for start in range(0, sequences.count, per_batch):
                batch = sequences.select(tensor(order[start : start + per_batch]))
                if not len(batch.old_log_probs):
                    continue  # only waiting slots: nothing to learn from
                logits, values = batch.unroll(agent)
                self._learn(
                    logits,
                    values,
                    batch.actions,
                    batch.old_log_probs,
                    batch.advantages,
                    batch.returns,
                    losses,
                )
        if not losses["policy"]:
            raise ValueError("an iteration of a recurrent network held no real transition")
        with torch.no_grad():
            everything = sequences.select(tensor(np.arange(sequences.count)))
            logits, _ = everything.unroll(agent)
        return self._report(logits, everything.actions, everything.old_log_probs, losses)


def collection_block(config: PPOConfig, balloons: int, recurrent: bool) -> int:
    """The rows an iteration's collection comes in (see :class:`Collector`): for a recurrent
    network the sequence length of an iteration of ``steps_per_iteration / (num_envs ×
    balloons)`` rows, so that sequences cut any iteration evenly; else 1."""
    if not recurrent:
        return 1
    rows = config.steps_per_iteration // (config.num_envs * balloons)
    return sequence_length(rows, config.minibatch_size)


def most_iteration_steps(config: PPOConfig, balloons: int, block: int) -> int:
    """The most real transitions one iteration collects: fewer than ``steps_per_iteration``
    before its last block, which adds at most a block of every slot."""
    return config.steps_per_iteration - 1 + block * config.num_envs * balloons


def sequence_length(rows: int, minibatch_size: int) -> int:
    """The steps of each sequence a recurrent network learns from: the most that divide an
    iteration's rows (steps per slot) and fit in a minibatch."""
    return max(n for n in range(1, min(rows, minibatch_size) + 1) if rows % n == 0)


def _cut(array: np.ndarray, length: int) -> np.ndarray:
    """(T, B, ...) as (length, S, ...): T / length sequences of each slot, sequence
    ``chunk · B + slot`` holding steps ``chunk · length`` to ``(chunk + 1) · length - 1``."""
    rows, slots = array.shape[:2]
    chunks = array.reshape(rows // length, length, slots, *array.shape[2:]).swapaxes(0, 1)
    return chunks.reshape(length, (rows // length) * slots, *array.shape[2:])


@dataclass
class Sequences:
    """An iteration's samples as S sequences of ``length`` steps of one slot, arrays (L, S, ...),
    each with the memory stored for its first step (S, H); or, :meth:`select`-ed, a minibatch of
    them whose per-step fields (``actions`` …) hold its real transitions only."""

    length: int
    observations: torch.Tensor
    memory: torch.Tensor
    starts: torch.Tensor
    valid: torch.Tensor
    actions: torch.Tensor
    old_log_probs: torch.Tensor
    advantages: torch.Tensor
    returns: torch.Tensor

    @classmethod
    def of(
        cls,
        samples: Samples,
        length: int,
        old_log_probs: np.ndarray,
        advantages: np.ndarray,
        returns: np.ndarray,
        tensor: Any,
    ) -> Sequences:
        def cut(array: np.ndarray) -> torch.Tensor:
            return tensor(_cut(array, length))

        rows = len(samples.observations)
        memory = samples.memory[::length].reshape(-1, samples.memory.shape[-1])
        return cls(
            length,
            cut(samples.observations),
            tensor(memory),
            cut(samples.starts),
            cut(samples.valid),
            cut(samples.actions),
            cut(old_log_probs.astype(np.float32)),
            cut(advantages.reshape(rows, -1).astype(np.float32)),
            cut(returns.reshape(rows, -1).astype(np.float32)),
        )

    @property
    def count(self) -> int:
        return self.observations.shape[1]

    def select(self, chosen: torch.Tensor) -> Sequences:
        """The sequences ``chosen``; their per-step fields flattened to the real transitions."""
        valid = self.valid[:, chosen].reshape(-1)

        def real(values: torch.Tensor) -> torch.Tensor:
            return values[:, chosen].reshape(-1, *values.shape[2:])[valid]

        return Sequences(
            self.length,
            self.observations[:, chosen],
            self.memory[chosen],
            self.starts[:, chosen],
            self.valid[:, chosen],
            real(self.actions),
            real(self.old_log_probs),
            real(self.advantages),
            real(self.returns),
        )

    def unroll(self, agent: Agent) -> tuple[torch.Tensor, torch.Tensor]:
        """The agent's logits and values at this minibatch's real transitions."""
        logits, values, _ = agent.unroll(self.observations, self.memory, self.starts)
        valid = self.valid.reshape(-1)
        return logits.reshape(valid.numel(), -1)[valid], values.reshape(-1)[valid]
