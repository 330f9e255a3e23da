"""The student actor pi_S(o_trans, beta_est): the intent estimator and the actor MLP in one
module, exported as one policy file.

A *filtered* student (``estimate_lowpass_s`` > 0) puts the low-pass of :mod:`paint_data.lowpass`
between its estimator and its actor: the actor reads the filtered estimate, state the student
carries from step to step. Its policy file's graph (:class:`FilteredStudentGraph`) takes that
state as the input ``estimate_state`` and returns the next as ``estimate_state_next``; a row of
NaN starts a row's filter at its estimate (an episode's first step)."""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from paint_data.lowpass import lowpass_gain
from paint_data.networks.mlp import WrenchNet, mlp
from paint_data.sim.embodiment import ARM, Embodiment
from paint_data.task import CONTROL_DT_S

__all__ = ["StudentActor", "FilteredStudentGraph"]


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
        estimate_lowpass_s: time constant (s) of the low-pass on beta_est before the actor
            (0: none). ``forward`` then expects ``beta`` already filtered (training feeds the
            filtered estimates of each episode; without ``beta`` it acts as at an episode's
            first step); :meth:`step` runs the filter.
        dt_s: the control step (s) the filter advances by.
    """

    def __init__(self, history: int, estimator: WrenchNet | None, estimator_history: int,
                 obs_mean, obs_std, wrench_scale, hidden=(128, 128, 128),
                 init_std: float = 0.3, embodiment: Embodiment = ARM,
                 estimate_lowpass_s: float = 0.0, dt_s: float = CONTROL_DT_S):
        super().__init__()
        if estimate_lowpass_s and estimator is None:
            raise ValueError("a filtered student needs an estimator")
        self.estimate_lowpass_s, self.dt_s = float(estimate_lowpass_s), float(dt_s)
        self.estimate_gain = lowpass_gain(self.estimate_lowpass_s, self.dt_s)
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

    def filter_estimate(self, estimate: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
        """One step of the low-pass from ``state`` (n, 3; NaN rows start at ``estimate``)."""
        previous = torch.where(torch.isnan(state), estimate, state)
        return previous + self.estimate_gain * (estimate - previous)

    def step(self, policy: torch.Tensor, state: torch.Tensor):
        """(action_mean, action_std, next state) of a filtered student at one control step."""
        filtered = self.filter_estimate(self.estimate(policy), state)
        mean, std = self.forward(policy, filtered)
        return mean, std, filtered

    def forward(self, policy: torch.Tensor, beta: torch.Tensor | None = None):
        x = (policy - self.obs_mean) / self.obs_std
        if self.estimator is not None:
            beta = self.estimate(policy) if beta is None else beta
            x = torch.cat([x, beta / self.wrench_scale], dim=1)
        mean = self.actor(x)
        return mean, torch.exp(self.log_std).expand_as(mean)


class FilteredStudentGraph(nn.Module):
    """The exported graph of a filtered student: (policy, estimate_state) -> (action_mean,
    action_std, estimate_state_next)."""

    def __init__(self, student: StudentActor):
        super().__init__()
        self.student = student

    def forward(self, policy: torch.Tensor, estimate_state: torch.Tensor):
        return self.student.step(policy, estimate_state)
