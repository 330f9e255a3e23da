"""The torch module a PPO actor's policy file is exported from (teacher, Pure RL,
Force-Estimator baseline, RL fine-tuned student)."""

from __future__ import annotations

import copy

import torch
from torch import nn

__all__ = ["ExportedActor"]


class ExportedActor(nn.Module):
    """policy (n, H * frame_dim) [, wrench (n, 3) [, wrench_latched (n, 1)]] -> (action_mean,
    action_std).

    A frozen copy of an rsl_rl actor: its observation normaliser, its MLP and its action std
    as a constant; with ``estimator`` the estimator's output on the last frames of ``policy``
    replaces the wrench input (the Force-Estimator baseline, the RL fine-tuned student).

    Args:
        actor: rsl_rl's ``MLPModel`` actor (``obs_normalizer``, ``mlp``, ``distribution``).
        estimator: a torch ``WrenchNet`` (e.g. ``formats.estimator_file.torch_estimator``),
            or None.
    """

    def __init__(self, actor, estimator: nn.Module | None = None):
        super().__init__()
        self.normalizer = copy.deepcopy(actor.obs_normalizer).eval()
        self.mlp = copy.deepcopy(actor.mlp).eval()
        dist = actor.distribution
        std = (dist.log_std_param.detach().exp() if dist.std_type == "log"
               else dist.std_param.detach())
        self.register_buffer("std", std.clone())
        self.estimator = estimator
        # the estimator reads the last frames of o_trans: as many values as its input mean
        self.estimator_width = estimator.in_mean.numel() if estimator is not None else 0

    def forward(self, policy, wrench=None, wrench_latched=None):
        if self.estimator is not None:
            wrench = self.estimator(policy[:, -self.estimator_width:])
        inputs = torch.cat([g for g in (policy, wrench, wrench_latched) if g is not None],
                           dim=-1)
        mean = self.mlp(self.normalizer(inputs))
        return mean, self.std.expand_as(mean)
