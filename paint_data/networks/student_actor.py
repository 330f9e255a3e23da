"""The student actor pi_S(o_trans, beta_est): the intent estimator and the actor MLP in one
module, exported as one policy file."""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from paint_data.networks.mlp import WrenchNet, mlp
from paint_data.sim.embodiment import ARM, Embodiment

__all__ = ["StudentActor"]


class StudentActor(nn.Module):
    """o_trans (n, H * frame_dim) -> (action_mean, action_std), estimator inside, for one
    embodiment's o_trans and action (:mod:`paint_data.sim.embodiment`).

    Args:
        history: H frames of o_trans.
        estimator: a ``WrenchNet`` on the last ``estimator.history`` frames, or None.
        estimator_history: frames the estimator reads.
        obs_mean, obs_std: o_trans normalisation (H * frame_dim,).
        wrench_scale: beta_est is divided by this (3,) before the actor.
        hidden: actor hidden widths.
        init_std: initial action std (normalised action units).
        embodiment: whose o_trans it reads and whose action it outputs (``ARM`` by default).
    """

    def __init__(self, history: int, estimator: WrenchNet | None, estimator_history: int,
                 obs_mean, obs_std, wrench_scale, hidden=(128, 128, 128),
                 init_std: float = 0.3, embodiment: Embodiment = ARM):
        super().__init__()
        self.history, self.estimator_history = history, estimator_history
        self.estimator = estimator
        self.embodiment = embodiment
        extra = 3 if estimator is not None else 0
        self.actor = mlp(embodiment.o_trans_width(history) + extra, hidden,
                         embodiment.action_dim)
        self.log_std = nn.Parameter(torch.full((embodiment.action_dim,), math.log(init_std)))
        self.register_buffer("obs_mean", torch.tensor(np.array(obs_mean, dtype=np.float32)))
        self.register_buffer("obs_std", torch.tensor(np.array(obs_std, dtype=np.float32)))
        self.register_buffer("wrench_scale",
                             torch.tensor(np.array(wrench_scale, dtype=np.float32)))

    def estimate(self, policy: torch.Tensor) -> torch.Tensor:
        """beta_est (n, 3) from the last ``estimator_history`` frames of ``policy``."""
        return self.estimator(self.embodiment.last_frames(policy, self.estimator_history))

    def forward(self, policy: torch.Tensor, beta: torch.Tensor | None = None):
        x = (policy - self.obs_mean) / self.obs_std
        if self.estimator is not None:
            beta = self.estimate(policy) if beta is None else beta
            x = torch.cat([x, beta / self.wrench_scale], dim=1)
        mean = self.actor(x)
        return mean, torch.exp(self.log_std).expand_as(mean)
