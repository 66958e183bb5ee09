"""The PPO loss of one minibatch and its gradients, written out by hand.

For networks this small (two 128-64-32 MLPs, minibatches of 32) autograd's bookkeeping costs two
to three times the arithmetic: one update of the paper's protocol does 320 of these per
iteration. So the forward pass keeps its activations and the backward pass is spelled out below,
layer by layer, with the same torch operations autograd would run. ``tests/train/test_ppo.py``
holds these gradients to autograd's (:class:`~ballooncomp.train.ppo.Agent` keeps an ordinary
``forward`` for everything else).

The loss, averaged over the minibatch of B samples:

    policy  −mean(min(r A, clip(r, 1 − ε, 1 + ε) A)),  r = exp(log π(a|s) − log π_old(a|s))
    value   mean((V(s) − R)²)
    entropy −c · mean(H(π(·|s)))  (when c > 0)
"""

from __future__ import annotations

from typing import NamedTuple

import torch


class MinibatchLoss(NamedTuple):
    policy_loss: torch.Tensor
    value_loss: torch.Tensor
    entropy: torch.Tensor | None  # only when the loss weighs it
    gradients: dict[str, torch.Tensor]  # parameter name → gradient, shaped as the parameter


@torch.no_grad()
def ppo_loss_and_gradients(
    agent: torch.nn.Module,
    observations: torch.Tensor,
    actions: torch.Tensor,
    old_log_probs: torch.Tensor,
    advantages: torch.Tensor,
    returns: torch.Tensor,
    clip: float,
    entropy_coef: float = 0.0,
    out: dict[str, torch.Tensor] | None = None,
) -> MinibatchLoss:
    """The minibatch's losses and d(loss)/d(parameter) for every parameter of ``agent``.

    With ``out`` (parameter name → a tensor shaped as the parameter, e.g. views of the flat
    buffer the optimizer steps) the gradients are written there instead of into new tensors.
    The entropy is computed only when ``entropy_coef`` weighs it (else it is ``None``).
    """
    count = len(observations)
    weights = [w.detach() for w in agent.weights_]
    biases = [b.detach() for b in agent.biases]
    actor_weight, actor_bias = agent.actor_head.weight.detach(), agent.actor_head.bias.detach()
    critic_weight, critic_bias = agent.critic_head.weight.detach(), agent.critic_head.bias.detach()

    # Forward, keeping each layer's input. Index 0 of the stacked layers is the actor's.
    layer_inputs = [observations.expand(2, *observations.shape)]
    hidden = layer_inputs[0]
    for weight, bias in zip(weights, biases, strict=True):
        hidden = torch.relu(torch.baddbmm(bias, hidden, weight))
        layer_inputs.append(hidden)
    logits = torch.addmm(actor_bias, hidden[0], actor_weight.t())
    values = torch.addmm(critic_bias, hidden[1], critic_weight.t()).squeeze(-1)
    log_probs_all = torch.log_softmax(logits, dim=-1)
    probabilities = log_probs_all.exp()
    ratio = torch.exp(log_probs_all.gather(1, actions[:, None]).squeeze(1) - old_log_probs)
    unclipped = ratio * advantages
    clipped = torch.clamp(ratio, 1 - clip, 1 + clip) * advantages
    policy_loss = -torch.minimum(unclipped, clipped).mean()
    value_loss = torch.square(values - returns).mean()

    # d(policy loss)/d log π(a|s): −r A / B where the unclipped term is the minimum, else 0
    # (where both are equal the clip is inactive and the derivative is the same).
    d_log_prob = torch.where(unclipped <= clipped, -unclipped / count, 0.0)
    # d log π(a|s) / d logits = one-hot(a) − π; the entropy adds (c / B) π (log π + H).
    d_logits = -probabilities * d_log_prob[:, None]
    d_logits.scatter_add_(1, actions[:, None], d_log_prob[:, None])
    entropy = None
    if entropy_coef:
        per_sample = -(probabilities * log_probs_all).sum(-1, keepdim=True)
        entropy = per_sample.mean()
        d_logits += (entropy_coef / count) * probabilities * (log_probs_all + per_sample)
    d_values = (2.0 / count) * (values - returns)

    slot = (out or {}).get  # where each gradient goes (None: into a new tensor)
    gradients = {
        "actor_head.weight": torch.mm(d_logits.t(), hidden[0], out=slot("actor_head.weight")),
        "actor_head.bias": torch.sum(d_logits, 0, out=slot("actor_head.bias")),
        "critic_head.weight": torch.mm(
            d_values[None, :], hidden[1], out=slot("critic_head.weight")
        ),
        "critic_head.bias": torch.sum(d_values, 0, keepdim=True, out=slot("critic_head.bias")),
    }
    d_hidden = torch.stack([d_logits @ actor_weight, d_values[:, None] @ critic_weight])
    for layer in range(len(weights) - 1, -1, -1):
        # Through the ReLU: the gradient where its output was positive (autograd's own op).
        d_hidden = torch.ops.aten.threshold_backward(d_hidden, layer_inputs[layer + 1], 0)
        weight_key, bias_key = f"weights_.{layer}", f"biases.{layer}"
        inputs = layer_inputs[layer].transpose(1, 2)
        gradients[weight_key] = torch.bmm(inputs, d_hidden, out=slot(weight_key))
        gradients[bias_key] = torch.sum(d_hidden, 1, keepdim=True, out=slot(bias_key))
        if layer:
            d_hidden = torch.bmm(d_hidden, weights[layer].transpose(1, 2))
    return MinibatchLoss(policy_loss, value_loss, entropy, gradients)
