"""The networks PPO trains, each registered by name: the contract, the built-ins, the spec check.

An agent (:class:`Agent`) is an actor and a critic: from flat observations (B, D), the logits of
a factorised categorical over ``action_nvec`` (one set per part of the action, the
log-probability of an action the sum of its parts') and a value. A network is a subclass of
:class:`Agent` registered under a name:

* ``mlp`` (:class:`MLPAgent`): separate actor and critic MLPs (the paper's), or one trunk;
* ``gru`` (:class:`GRUAgent`): a GRU of ``hidden[0]`` units feeding both heads, its state
  (the *memory*) carried by each balloon from step to step, for what one observation does not
  show (partial observability);
* a third party's, declared in the entry-point group ``ballooncomp.networks`` (as tasks are in
  ``ballooncomp.tasks``), or registered from Python with :func:`register_network`.

A training config (``ppo.network``) and a checkpoint's spec name a network by its registered
name only, never by an import path: a file a stranger shares cannot make ballooncomp import
code (docs/training.md). Each network declares its ``Settings``, a strict model whose every
field is bounded, so that :func:`checked_spec` validates any network's saved spec and holds its
weights to the shapes that spec makes (on the meta device) before anything is allocated.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
import torch
from pydantic import Field, ValidationError
from torch import nn

from ballooncomp.core.errors import FieldProblem, format_path, problems
from ballooncomp.core.plugins import Entry, PluginLoadError, Registry
from ballooncomp.core.schema import LISTS, StrictModel
from ballooncomp.train.acting import NumpyPolicy, Policy, TorchPolicy
from ballooncomp.train.rundir import RunDirectoryError

#: a network's hidden layer sizes (a training config's, and a saved agent's spec)
HiddenSizes = Annotated[
    tuple[Annotated[int, Field(ge=1, le=4096)], ...], LISTS, Field(min_length=1, max_length=16)
]
#: the activations a network may use between its hidden layers
Activation = Literal["relu", "tanh"]
ACTIVATIONS: dict[str, type[nn.Module]] = {"relu": nn.ReLU, "tanh": nn.Tanh}

#: the largest observation a saved agent may take: 5 floats per wind station (10,000 at most)
#: and 4 per other balloon (100,000 at most), with room to spare
MAX_OBSERVATION = 1_000_000
#: the most choices of one part of an action (as many as a hidden layer's units)
MAX_CHOICES = 4096


def mlp(sizes: Sequence[int], activation: str) -> nn.Sequential:
    """Linear layers of ``sizes``, the activation between them (none after the last)."""
    layers: list[nn.Module] = []
    for number, (size_in, size_out) in enumerate(itertools.pairwise(sizes)):
        layers.append(nn.Linear(size_in, size_out))
        if number < len(sizes) - 2:
            layers.append(ACTIVATIONS[activation]())
    return nn.Sequential(*layers)


class Agent(nn.Module):
    """The contract of a network PPO trains: an actor and a critic over flat observations.

    A subclass sets ``name`` and ``Settings`` (its fields besides the sizes), takes
    ``(observation_size, action_nvec, **settings, orthogonal=False)``, keeps each setting as an
    attribute of that name (its spec reads them back), and has ``actor`` and ``critic`` modules
    (``grad_clip_norm`` clips each one's gradient norm). A feedforward network implements
    :meth:`forward`; a recurrent one sets ``memory_size`` and implements :meth:`step`.
    """

    #: the name it is registered under, recorded in its spec
    name: ClassVar[str]
    #: its settings besides the sizes: a StrictModel, every field bounded and with a default
    Settings: ClassVar[type[StrictModel]]
    #: floats of memory each balloon carries from step to step (a recurrent network's state)
    memory_size: int = 0

    def __init__(self, observation_size: int, action_nvec: Sequence[int]) -> None:
        super().__init__()
        self.observation_size = int(observation_size)
        self.action_nvec = tuple(int(n) for n in action_nvec)

    def forward(self, observations: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Logits (B, sum of nvec) and values (B,) for flat observations (B, D)."""
        raise NotImplementedError(f"{type(self).__name__} is recurrent: use step or unroll")

    def step(
        self, observations: torch.Tensor, memory: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """A recurrent network's step: logits (B, A), values (B,) and the memory after it
        (B, memory_size), from observations (B, D) and the memory each row carries."""
        raise NotImplementedError(f"{type(self).__name__} is not recurrent: call it")

    def unroll(
        self, observations: torch.Tensor, memory: torch.Tensor, starts: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Steps through sequences: observations (T, B, D), the memory each sequence starts
        from (B, H), and where episodes start (T, B; the memory is cleared there, as a pilot
        clears it). Logits (T, B, A), values (T, B) and the memory after each step (T, B, H)."""
        outputs = []
        for t in range(len(observations)):
            memory = torch.where(starts[t, :, None], 0.0, memory)
            logits, values, memory = self.step(observations[t], memory)
            outputs.append((logits, values, memory))
        logits, values, memories = zip(*outputs, strict=True)
        return torch.stack(logits), torch.stack(values), torch.stack(memories)

    def log_prob_and_entropy(
        self, logits: torch.Tensor, actions: torch.Tensor, entropy: bool = True
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """log π(a|s) (B,) of actions (B, K), and the entropy (B,) (None without ``entropy``):
        sums over the K parts."""
        log_prob, total = 0.0, 0.0
        parts = (
            torch.split(logits, self.action_nvec, dim=-1) if len(self.action_nvec) > 1 else [logits]
        )
        for part, logit in enumerate(parts):
            log_probs = torch.log_softmax(logit, dim=-1)
            log_prob = log_prob + log_probs.gather(1, actions[:, part : part + 1]).squeeze(1)
            if entropy:
                total = total - (log_probs.exp() * log_probs).sum(-1)
        return log_prob, total if entropy else None

    def spec(self) -> dict[str, Any]:
        """What it takes to rebuild this agent (plain data: loads with weights_only=True)."""
        settings = {key: getattr(self, key) for key in self.Settings.model_fields}
        return {
            "network": self.name,
            "observation_size": self.observation_size,
            "action_nvec": list(self.action_nvec),
            **self.Settings.model_validate(settings).model_dump(mode="json"),
        }

    def weights(self) -> dict[str, torch.Tensor]:
        """A copy of the state dict, detached from the optimizer's parameters."""
        return {key: value.detach().clone() for key, value in self.state_dict().items()}

    def policy(self) -> Policy:
        """The actor for acting (collection, tests, pilots): here the torch network itself."""
        return TorchPolicy(self)

    def prefer_nothing(self, probability: float) -> None:
        """Start the task action's part of the policy (the second of ``action_nvec``) at
        ``probability`` for its action 0, nothing, the others alike, through the bias of the
        actor's last layer (with a small head, as orthogonal initialisation makes it, the
        logits are nearly that bias). Nothing for an action of one part, or a network
        without an ``actor``."""
        actor = getattr(self, "actor", None)
        if len(self.action_nvec) < 2 or actor is None:
            return
        first, count = self.action_nvec[0], self.action_nvec[1]
        head = _last_linear(actor)
        with torch.no_grad():
            head.bias[first : first + count] = 0.0
            head.bias[first] = float(np.log(probability * (count - 1) / (1.0 - probability)))

    def _orthogonal(self) -> None:
        """CleanRL's initialisation: orthogonal weights (√2; a recurrent cell's 1), zero biases,
        a small policy head and a unit value head."""
        for module in self.modules():
            if isinstance(module, nn.Linear):
                nn.init.orthogonal_(module.weight, np.sqrt(2))
                nn.init.zeros_(module.bias)
            elif isinstance(module, nn.RNNCellBase):
                for parameter_name, parameter in module.named_parameters():
                    if "bias" in parameter_name:
                        nn.init.zeros_(parameter)
                    else:
                        nn.init.orthogonal_(parameter, 1.0)
        for head, gain in ((_last_linear(self.actor), 0.01), (_last_linear(self.critic), 1.0)):
            nn.init.orthogonal_(head.weight, gain)


def _last_linear(module: nn.Module) -> nn.Linear:
    return [m for m in module.modules() if isinstance(m, nn.Linear)][-1]


# ---------------------------------------------------------------------------- mlp
class MLPSettings(StrictModel):
    """The ``mlp`` network's settings (a training config's ``ppo`` fields of these names)."""

    hidden: HiddenSizes = Field((128, 64, 32), description="hidden layer sizes of actor and critic")
    activation: Activation = Field("relu", description="the activation between hidden layers")
    shared_network: bool = Field(
        False, description="one trunk of hidden layers for actor and critic (the paper: separate)"
    )


class MLPAgent(Agent):
    """``mlp``: actor and critic MLPs, no weights shared unless ``shared_network`` (one trunk of
    hidden layers feeds both heads; the paper: separate networks, the default). ``orthogonal``:
    CleanRL's initialisation; otherwise PyTorch's default (the paper's)."""

    name = "mlp"
    Settings = MLPSettings

    def __init__(
        self,
        observation_size: int,
        action_nvec: Sequence[int],
        hidden: Sequence[int] = (128, 64, 32),
        activation: str = "relu",
        shared_network: bool = False,
        orthogonal: bool = False,
    ) -> None:
        super().__init__(observation_size, action_nvec)
        self.hidden, self.activation = tuple(hidden), activation
        self.shared_network = shared_network
        outputs = sum(self.action_nvec)
        if shared_network:
            trunk = mlp([self.observation_size, *self.hidden], activation)
            self.trunk = nn.Sequential(trunk, ACTIVATIONS[activation]())
            self.actor = nn.Linear(self.hidden[-1], outputs)
            self.critic = nn.Linear(self.hidden[-1], 1)
        else:
            self.trunk = nn.Identity()
            self.actor = mlp([self.observation_size, *self.hidden, outputs], activation)
            self.critic = mlp([self.observation_size, *self.hidden, 1], activation)
        if orthogonal:
            self._orthogonal()

    def forward(self, observations: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        features = self.trunk(observations)
        return self.actor(features), self.critic(features).squeeze(-1)

    def policy(self) -> Policy:
        """A numpy copy of the actor when it is a plain MLP (an order of magnitude cheaper than
        a torch call per step for small batches), else the torch actor."""
        layers = self._numpy_layers()
        if layers is not None:
            return NumpyPolicy(layers, self.activation, self.action_nvec)
        return TorchPolicy(self)

    def _numpy_layers(self) -> list[tuple[np.ndarray, np.ndarray]] | None:
        """The actor's (weight (in, out), bias) per layer, if it is Linear layers with the
        agent's activation between them; None for any other network."""
        modules = [*self.trunk.modules(), *self.actor.modules()]
        linears = [m for m in modules if isinstance(m, nn.Linear)]
        plain = nn.Linear | nn.Sequential | nn.Identity | ACTIVATIONS[self.activation]
        if any(not isinstance(m, plain) for m in modules) or type(self).forward is not (
            MLPAgent.forward
        ):
            return None
        return [
            (
                linear.weight.detach().cpu().numpy().T.copy(),
                linear.bias.detach().cpu().numpy().copy(),
            )
            for linear in linears
        ]


# ---------------------------------------------------------------------------- gru
class GRUSettings(StrictModel):
    """The ``gru`` network's settings (a training config's ``ppo`` fields of these names)."""

    hidden: HiddenSizes = Field(
        (128, 64, 32),
        description="the GRU's units (the first), then the hidden layers of each head",
    )
    activation: Activation = Field("relu", description="the activation between head layers")


class GRUAgent(Agent):
    """``gru``: a GRU cell of ``hidden[0]`` units reads each observation into the memory the
    balloon carries; the actor and the critic heads (MLPs of ``hidden[1:]``) read the memory.
    Memory is cleared where an episode starts."""

    name = "gru"
    Settings = GRUSettings

    def __init__(
        self,
        observation_size: int,
        action_nvec: Sequence[int],
        hidden: Sequence[int] = (128, 64, 32),
        activation: str = "relu",
        orthogonal: bool = False,
    ) -> None:
        super().__init__(observation_size, action_nvec)
        self.hidden, self.activation = tuple(hidden), activation
        self.memory_size = self.hidden[0]
        self.cell = nn.GRUCell(self.observation_size, self.memory_size)
        heads = [self.memory_size, *self.hidden[1:]]
        self.actor = mlp([*heads, sum(self.action_nvec)], activation)
        self.critic = mlp([*heads, 1], activation)
        if orthogonal:
            self._orthogonal()

    def step(
        self, observations: torch.Tensor, memory: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        memory = self.cell(observations, memory)
        return self.actor(memory), self.critic(memory).squeeze(-1), memory

    def unroll(
        self, observations: torch.Tensor, memory: torch.Tensor, starts: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        memories = []  # the cell step by step, then each head once over all steps
        for t in range(len(observations)):
            memory = self.cell(observations[t], torch.where(starts[t, :, None], 0.0, memory))
            memories.append(memory)
        stacked = torch.stack(memories)
        return self.actor(stacked), self.critic(stacked).squeeze(-1), stacked


# ----------------------------------------------------------------------- registry
#: the registered networks: the built-ins, then the entry-point group's and register_network's
networks: Registry[Agent] = Registry(
    "ballooncomp.networks",
    kind="network",
    noun="network",
    base=lambda: Agent,
    base_name="ballooncomp.train.networks.Agent",
    listing="docs/training.md says how to add one",
    entries={
        cls.name: Entry(cls.name, f"{__name__}:{cls.__qualname__}", "ballooncomp", cls)
        for cls in (MLPAgent, GRUAgent)
    },
)


def register_network(network: type[Agent], *, source: str = "register_network()") -> None:
    """Register a network (a subclass of :class:`Agent`) under its ``name``, so that training
    configs and checkpoints can name it."""
    name = getattr(network, "name", None)
    if not isinstance(name, str) or not name:
        raise TypeError(f"register_network({network!r}) needs a network class with a name")
    networks.register(name, network, source)


def network(name: str) -> type[Agent]:
    """The network registered as ``name`` (a KeyError naming the known ones, an ImportError
    naming a broken plug-in or one registered under another name than its own: its spec
    records its ``name``, which must find it again)."""
    cls = networks.get(name)
    if getattr(cls, "name", None) != name:
        raise PluginLoadError(
            f"network plug-in {name!r} ({networks.sources()[name][0]}) is named "
            f"{getattr(cls, 'name', None)!r}: register it under its own name"
        )
    return cls


#: the training config's ``ppo`` fields that are network settings, whichever networks take them
PPO_SETTINGS = ("hidden", "activation", "shared_network")


def network_settings(
    name: str, ppo: Mapping[str, Any], options: Mapping[str, Any], defaults: Mapping[str, Any]
) -> dict[str, Any]:
    """The settings of network ``name`` from a training config's ``ppo`` fields (``hidden``,
    ``activation``, ``shared_network``, where the network takes them) and ``network_options``
    (its other settings), validated by its ``Settings``; a FieldProblem at the ``ppo`` path of
    what is wrong. A ``ppo`` field the network does not take must keep its default."""
    try:
        settings = network(name).Settings
    except (KeyError, PluginLoadError) as error:
        raise FieldProblem.at(("network",), str(error)) from None
    fields = settings.model_fields
    wrong = [
        ((key,), f"the {name} network takes no {key} (its settings: {', '.join(fields)})")
        for key in PPO_SETTINGS
        if key not in fields and ppo[key] != defaults[key]
    ] + [
        (("network_options", key), f"set it as ppo.{key}, not in network_options")
        for key in options
        if key in PPO_SETTINGS
    ]
    if wrong:
        raise FieldProblem(wrong)
    given = {key: ppo[key] for key in PPO_SETTINGS if key in fields}
    try:
        return settings.model_validate({**given, **options}).model_dump()
    except ValidationError as error:
        found = problems(error, settings)
        raise FieldProblem([(_ppo_path(path), what) for path, what in found]) from None


def _ppo_path(path: Sequence[str | int]) -> tuple[str | int, ...]:
    """Where a network setting is in a training config's ``ppo``: its own field, or
    ``network_options``."""
    own = bool(path) and path[0] in PPO_SETTINGS
    return tuple(path) if own else ("network_options", *path)


def make_agent(
    name: str,
    observation_size: int,
    action_nvec: Sequence[int],
    settings: Mapping[str, Any],
    orthogonal: bool = False,
) -> Agent:
    """A new agent of network ``name`` with these (validated) settings."""
    return network(name)(observation_size, action_nvec, **settings, orthogonal=orthogonal)


# ------------------------------------------------------------------- saved specs
class AgentSpec(StrictModel):
    """A saved agent's sizes and network, as :meth:`Agent.spec` writes them, within the limits
    a training config has: what a checkpoint may ask to be built (with the network's own
    settings: :func:`spec_model`)."""

    network: str = Field(
        "mlp", description="the registered network (none: an agent saved before networks had names)"
    )
    observation_size: int = Field(
        ge=1, le=MAX_OBSERVATION, description="the floats the agent observes"
    )
    action_nvec: Annotated[tuple[Annotated[int, Field(ge=1, le=MAX_CHOICES)], ...], LISTS] = Field(
        min_length=1, max_length=2, description="choices of each part of an action"
    )


@functools.cache
def spec_model(cls: type[Agent]) -> type[AgentSpec]:
    """The model of a saved spec of network ``cls``: the sizes and its settings."""
    return type(f"{cls.__name__}Spec", (AgentSpec, cls.Settings), {"__module__": __name__})


def make_from_spec(spec: Mapping[str, Any]) -> Agent:
    """The agent a spec describes (a validated one: see :func:`checked_spec`)."""
    cls = network(spec.get("network", "mlp"))
    settings = {key: spec[key] for key in cls.Settings.model_fields}
    return cls(spec["observation_size"], spec["action_nvec"], **settings)


def load_agent(checkpoint: Mapping[str, Any], path: Path) -> Agent:
    """The agent a checkpoint saved, with its weights; its spec and weights checked first."""
    agent = make_from_spec(checked_spec(checkpoint, path).model_dump())
    agent.load_state_dict(checkpoint["weights"])
    return agent


_DAMAGED = "; the checkpoint is damaged or was not written by ballooncomp"


def checked_spec(checkpoint: Mapping[str, Any], path: Path) -> AgentSpec:
    """A checkpoint's agent spec, every field validated (type, range, the network's own
    settings), and its weights held to the network that spec makes (names, shapes, finite
    floats) — all before any network is built, so that a damaged or hostile checkpoint
    (``hidden: [3000000, 3000000]`` would ask for 36 TB) is one RunDirectoryError naming the
    file and the field. The network must be registered here: a spec names no code to import."""
    data = checkpoint["agent"]
    model = spec_model(_spec_network(data, path)) if isinstance(data, Mapping) else AgentSpec
    required = [key for key in model.model_fields if key != "network"]
    missing = [key for key in required if isinstance(data, Mapping) and key not in data]
    try:
        if missing:  # a saved spec names every setting: a default would hide a damaged one
            raise FieldProblem([((key,), "is required") for key in missing])
        spec = model.model_validate(data)
    except (ValidationError, FieldProblem) as error:
        found = error.problems if isinstance(error, FieldProblem) else problems(error, model)
        lines = "; ".join(f"{format_path(['agent', *where])}: {what}" for where, what in found)
        raise RunDirectoryError(f"{path}: {lines}{_DAMAGED}") from None
    with torch.device("meta"):  # the network's shapes, nothing allocated
        shapes = {
            name: tuple(tensor.shape)
            for name, tensor in make_from_spec(spec.model_dump()).state_dict().items()
        }
    _check_weights(checkpoint["weights"], shapes, path)
    return spec


def _spec_network(data: Mapping[str, Any], path: Path) -> type[Agent]:
    """The registered network a saved spec names (``mlp`` when it names none)."""
    name = data.get("network", "mlp")
    known = networks.names()
    if not isinstance(name, str) or name not in known:
        shown = repr(name) if isinstance(name, str) and len(name) <= 40 else "a name"
        raise RunDirectoryError(
            f"{path}: agent.network: {shown} is no network registered here (known: "
            f"{', '.join(known)}); install the plug-in that provides it, or the checkpoint is "
            "damaged"
        )
    try:
        return network(name)
    except PluginLoadError as error:
        raise RunDirectoryError(f"{path}: agent.network: {error}") from None


def _check_weights(
    weights: Mapping[str, torch.Tensor], shapes: Mapping[str, tuple[int, ...]], path: Path
) -> None:
    unknown = sorted(map(repr, weights.keys() - shapes.keys()))
    missing = sorted(shapes.keys() - weights.keys())
    if unknown or missing:
        wrong = [f"hold {', '.join(unknown)[:200]}, which its agent has not"] if unknown else []
        wrong += [f"lack {', '.join(missing)[:200]}"] if missing else []
        raise RunDirectoryError(f"{path}: its weights {' and '.join(wrong)}{_DAMAGED}")
    for name, shape in shapes.items():
        tensor = weights[name]
        if tuple(tensor.shape) != shape:
            raise RunDirectoryError(
                f"{path}: weights.{name} is {_shape(tensor.shape)}, but the agent its spec "
                f"describes has {_shape(shape)}{_DAMAGED}"
            )
        if not tensor.is_floating_point():
            raise RunDirectoryError(f"{path}: weights.{name} is not of floats{_DAMAGED}")
        if not torch.isfinite(tensor.to(torch.float32)).all():  # as float32, as it is used
            raise RunDirectoryError(
                f"{path}: weights.{name} holds NaN or infinite values{_DAMAGED}"
            )


def _shape(shape: Sequence[int]) -> str:
    return " × ".join(map(str, shape)) or "a scalar"
