"""Starting an rsl_rl PPO actor from a trained policy, and training its fresh critic first.

Two starts, both exact (the PPO actor then acts like the file it came from):

- :func:`actor_from_policy_file`: a teacher policy file (``teacher.onnx``), e.g. to continue
  the shipped teacher under another reward;
- :func:`actor_from_student`: a distilled student's ``student.pt`` (RL fine-tuning, Eq. 9).

and the reverse of the first for distillation: :func:`student_actor_from_policy_file` starts
a student's actor as the teacher's (``StudentConfig.actor_init: teacher``).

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
           "zero_actions", "policy_file_actor", "policy_file_mlp",
           "student_actor_from_policy_file"]


def _linear_layers(mlp) -> list[torch.nn.Linear]:
    return [m for m in mlp if isinstance(m, torch.nn.Linear)]


def _freeze_normaliser(actor, mean: torch.Tensor, std: torch.Tensor, eps: float) -> None:
    norm = actor.obs_normalizer
    if norm._mean.shape[-1] != mean.numel():
        raise ConfigError(f"the policy reads {mean.numel()} values, this run's actor "
                          f"{norm._mean.shape[-1]}: same embodiment and H needed")
    norm._mean.copy_(mean.reshape(1, -1))
    norm._std.copy_(std.reshape(1, -1))
    norm._var.copy_((std ** 2).reshape(1, -1))
    norm.eps, norm.until = eps, 0  # until 0: the normaliser no longer updates


def policy_file_actor(path: str | Path) -> tuple[torch.Tensor, torch.Tensor, list, torch.Tensor]:
    """The actor exported in teacher policy file ``path``: (normaliser mean, divisor ``d``,
    [(weight, bias) of each linear layer], action std). The file's graph is
    ``(x - mean) / d -> MLP`` with ELU between the layers, ``d`` the normaliser's std plus its
    eps, and a constant action std; these are read from its initialisers by the nodes that use
    them, so the copy does not depend on the exporter's constant names.

    Raises:
        ConfigError: the graph is not a normalised MLP.
    """
    import onnx

    graph = onnx.load(str(path)).graph
    weights = {name: torch.from_numpy(value) for name, value in onnx_weights(path).items()}
    by_op = {node.op_type: node for node in graph.node if node.op_type in ("Sub", "Div")}
    gemms = [node for node in graph.node if node.op_type == "Gemm"]
    if not gemms or {"Sub", "Div"} - by_op.keys() or "std" not in weights:
        raise ConfigError(f"{path}: its actor is not an MLP with a normaliser")
    layers = [(weights[node.input[1]], weights[node.input[2]]) for node in gemms]
    return (weights[by_op["Sub"].input[1]].reshape(-1), weights[by_op["Div"].input[1]].reshape(-1),
            layers, weights["std"])


def policy_file_mlp(path: str | Path) -> tuple[torch.Tensor, torch.Tensor, torch.nn.Module,
                                               torch.Tensor]:
    """:func:`policy_file_actor` with its layers as one MLP holding the file's weights
    (:func:`paint_data.networks.mlp.mlp`, ELU between the layers): (normaliser mean,
    divisor, MLP, action std)."""
    from paint_data.networks.mlp import mlp

    mean, divisor, layers, std = policy_file_actor(path)
    net = mlp(layers[0][0].shape[1], tuple(w.shape[0] for w, _ in layers[:-1]),
              layers[-1][0].shape[0])
    with torch.no_grad():
        _copy_layers(_linear_layers(net), layers, path)
    return mean, divisor, net, std


def _copy_layers(linear: list[torch.nn.Linear], layers: list, path) -> None:
    if len(layers) != len(linear):
        raise ConfigError(f"{path}: its actor has {len(layers)} layers, this one {len(linear)}")
    for layer, (weight, bias) in zip(linear, layers):
        if weight.shape != layer.weight.shape:
            raise ConfigError(f"{path}: layer of shape {tuple(weight.shape)}, this actor's "
                              f"{tuple(layer.weight.shape)}")
        layer.weight.copy_(weight)
        layer.bias.copy_(bias)


def actor_from_policy_file(actor, path: str | Path, new_inputs: int = 0) -> None:
    """Copy the actor exported in teacher policy file ``path`` (:func:`policy_file_actor`)
    into rsl_rl's ``actor``. With ``new_inputs`` > 0 the actor reads that many more values
    after the file's (``wrench_latched``): their weights start at 0 and their normaliser at
    mean 0, std 1, so the actor starts as the file acts, whatever they hold.

    Raises:
        ConfigError: the file's layers or input width do not match ``actor``.
    """
    mean, divisor, layers, std = policy_file_actor(path)
    eps = float(actor.obs_normalizer.eps)
    if new_inputs:
        mean = torch.cat([mean, torch.zeros(new_inputs, dtype=mean.dtype)])
        divisor = torch.cat([divisor, torch.full((new_inputs,), 1.0 + eps, dtype=divisor.dtype)])
        weight, bias = layers[0]
        layers = [(torch.cat([weight, weight.new_zeros(weight.shape[0], new_inputs)], dim=1),
                   bias), *layers[1:]]
    with torch.no_grad():
        _copy_layers(_linear_layers(actor.mlp), layers, path)
        _freeze_normaliser(actor, mean, divisor - eps, eps)
        actor.distribution.log_std_param.copy_(std.log())


def student_actor_from_policy_file(student, path: str | Path) -> None:
    """Make ``student``'s actor (a :class:`~paint_data.networks.student_actor.StudentActor`
    with an estimator) an exact copy of the teacher's in policy file ``path``: the student
    then acts as the teacher would on its beta_est in place of the wrench.

    The teacher reads ``(cat(o_trans, wrench) - mean) / d``, the student ``(o_trans - obs_mean)
    / obs_std`` beside ``beta / wrench_scale``: the o_trans part takes the teacher's mean and
    divisor, the wrench scale its divisor, and the wrench mean moves into the first bias.

    Raises:
        ConfigError: the file's actor is not the student's (widths, layers) or the student
            has no estimator.
    """
    if student.estimator is None:
        raise ConfigError("a teacher's actor reads the wrench: the student needs an estimator")
    mean, divisor, layers, std = policy_file_actor(path)
    width = student.obs_mean.numel()
    if mean.numel() != width + 3:
        raise ConfigError(f"{path} reads {mean.numel()} values, the student {width} + 3: the "
                          "same embodiment and H needed")
    linear = _linear_layers(student.actor)
    first_weight, first_bias = layers[0]
    shift = first_weight[:, width:] @ (mean[width:] / divisor[width:])
    with torch.no_grad():
        _copy_layers(linear, [(first_weight, first_bias - shift), *layers[1:]], path)
        student.obs_mean.copy_(mean[:width])
        student.obs_std.copy_(divisor[:width])
        student.wrench_scale.copy_(divisor[width:])
        student.log_std.copy_(std.log())


def zero_actions(actor, indices) -> None:
    """Make the actor's mean 0 on action ``indices`` (normalised units: for arm targets, the
    default pose) by zeroing the last layer's rows; PPO can still move them from there."""
    last, rows = _linear_layers(actor.mlp)[-1], list(indices)
    with torch.no_grad():
        last.weight[rows] = 0.0
        last.bias[rows] = 0.0


def actor_from_student(actor, saved: dict) -> None:
    """Copy a distilled student's actor (``student.pt``'s dict) into rsl_rl's ``actor``; the
    wrench inputs are the estimator's output, normalised by the student's wrench scale."""
    state = saved["state_dict"]
    linear = _linear_layers(actor.mlp)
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
