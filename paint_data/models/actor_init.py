"""Starting an rsl_rl PPO actor from a trained policy, and training its fresh critic first.

Two starts, both exact (the PPO actor then acts like the file it came from):

- :func:`actor_from_policy_file`: a teacher policy file (``teacher.onnx``), e.g. to continue
  the shipped teacher under another reward;
- :func:`actor_from_student`: a distilled student's ``student.pt`` (RL fine-tuning, Eq. 9).

The observation normaliser is copied and frozen in both: a normaliser that kept learning
would shift every input under the copied weights. :func:`learn_with_critic_warmup` then
trains the critic alone before the actor moves.
"""

from __future__ import annotations

from pathlib import Path

import torch

from paint_data.errors import ConfigError
from paint_data.formats.onnx_spec import onnx_weights

__all__ = ["actor_from_policy_file", "actor_from_student", "learn_with_critic_warmup",
           "zero_actions"]


def _linear_layers(actor) -> list[torch.nn.Linear]:
    return [m for m in actor.mlp if isinstance(m, torch.nn.Linear)]


def _freeze_normaliser(actor, mean: torch.Tensor, std: torch.Tensor, eps: float) -> None:
    norm = actor.obs_normalizer
    if norm._mean.shape[-1] != mean.numel():
        raise ConfigError(f"the policy reads {mean.numel()} values, this run's actor "
                          f"{norm._mean.shape[-1]}: same embodiment and H needed")
    norm._mean.copy_(mean.reshape(1, -1))
    norm._std.copy_(std.reshape(1, -1))
    norm._var.copy_((std ** 2).reshape(1, -1))
    norm.eps, norm.until = eps, 0  # until 0: the normaliser no longer updates


def actor_from_policy_file(actor, path: str | Path) -> None:
    """Copy the actor exported in teacher policy file ``path`` into rsl_rl's ``actor``.

    The file's graph is ``(x - mean) / d -> MLP``, ``d`` the normaliser's std plus its eps,
    and a constant action std; these are read from its initialisers by the nodes that use
    them, so the copy does not depend on the exporter's constant names.

    Raises:
        ConfigError: the file's layers or input width do not match ``actor``.
    """
    import onnx

    graph = onnx.load(str(path)).graph
    weights = {name: torch.from_numpy(value) for name, value in onnx_weights(path).items()}
    by_op = {node.op_type: node for node in graph.node if node.op_type in ("Sub", "Div")}
    gemms = [node for node in graph.node if node.op_type == "Gemm"]
    linear = _linear_layers(actor)
    if len(gemms) != len(linear) or {"Sub", "Div"} - by_op.keys() or "std" not in weights:
        raise ConfigError(f"{path}: its actor ({len(gemms)} layers) is not an rsl_rl MLP of "
                          f"{len(linear)} layers with a normaliser")
    eps = float(actor.obs_normalizer.eps)
    with torch.no_grad():
        for layer, node in zip(linear, gemms):
            weight, bias = weights[node.input[1]], weights[node.input[2]]
            if weight.shape != layer.weight.shape:
                raise ConfigError(f"{path}: layer of shape {tuple(weight.shape)}, this run's "
                                  f"actor {tuple(layer.weight.shape)}")
            layer.weight.copy_(weight)
            layer.bias.copy_(bias)
        _freeze_normaliser(actor, weights[by_op["Sub"].input[1]],
                           weights[by_op["Div"].input[1]] - eps, eps)
        actor.distribution.log_std_param.copy_(weights["std"].log())


def zero_actions(actor, indices) -> None:
    """Make the actor's mean 0 on action ``indices`` (normalised units: for arm targets, the
    default pose) by zeroing the last layer's rows; PPO can still move them from there."""
    last, rows = _linear_layers(actor)[-1], list(indices)
    with torch.no_grad():
        last.weight[rows] = 0.0
        last.bias[rows] = 0.0


def actor_from_student(actor, saved: dict) -> None:
    """Copy a distilled student's actor (``student.pt``'s dict) into rsl_rl's ``actor``; the
    wrench inputs are the estimator's output, normalised by the student's wrench scale."""
    state = saved["state_dict"]
    linear = _linear_layers(actor)
    ours = sorted({int(k.split(".")[1]) for k in state if k.startswith("actor.")})
    if len(linear) != len(ours):
        raise ConfigError("the student's actor layers do not match rsl_rl's MLP")
    with torch.no_grad():
        for layer, index in zip(linear, ours):
            layer.weight.copy_(state[f"actor.{index}.weight"])
            layer.bias.copy_(state[f"actor.{index}.bias"])
        _freeze_normaliser(actor, torch.cat([state["obs_mean"], torch.zeros(3)]),
                           torch.cat([state["obs_std"], state["wrench_scale"]]), 0.0)
        actor.distribution.log_std_param.copy_(state["log_std"])


def learn_with_critic_warmup(runner, iterations: int, warmup: int, learning_rate: float) -> None:
    """``runner.learn(iterations)``, the first ``warmup`` of them with the actor frozen.

    With the actor frozen PPO's KL is zero, so an adaptive schedule would raise the learning
    rate to its cap; it is set back to ``learning_rate`` when the actor starts to train.
    """
    warmup = max(0, min(warmup, iterations - 1))
    if warmup:
        actor = runner.alg.actor
        for parameter in actor.parameters():
            parameter.requires_grad_(False)
        runner.learn(warmup)
        for parameter in actor.parameters():
            parameter.requires_grad_(True)
        runner.alg.learning_rate = learning_rate
        for group in runner.alg.optimizer.param_groups:
            group["lr"] = learning_rate
    runner.learn(iterations - warmup)
