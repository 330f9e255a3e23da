"""Multilayer perceptrons and the wrench network of the intent estimator."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from paint_data.sim.embodiment import ARM

__all__ = ["mlp", "WrenchNet"]


def mlp(in_dim: int, hidden: tuple[int, ...], out_dim: int = 3) -> nn.Sequential:
    """Linear layers of widths ``hidden`` with ELU between them, then a linear output."""
    layers, width = [], in_dim
    for size in hidden:
        layers += [nn.Linear(width, size), nn.ELU()]
        width = size
    layers.append(nn.Linear(width, out_dim))
    return nn.Sequential(*layers)


class WrenchNet(nn.Module):
    """o_trans (n, H * frame_dim) -> (n, 3) Fx, Fy (N), tau_z (N·m): standardise the flattened
    window, apply ``body``, scale the output back to N and N·m.

    Args:
        body: the network on standardised inputs.
        in_mean, in_std: (H * frame_dim,) input statistics.
        out_mean, out_std: (3,) output statistics.
        frame_dim: values per o_trans frame (the embodiment's).
    """

    def __init__(self, body: nn.Module, in_mean, in_std, out_mean, out_std,
                 frame_dim: int = ARM.frame_dim):
        super().__init__()
        self.body = body
        self.frame_dim = frame_dim
        for name, value in (("in_mean", in_mean), ("in_std", in_std),
                            ("out_mean", out_mean), ("out_std", out_std)):
            self.register_buffer(name, torch.tensor(np.array(value, dtype=np.float32)))

    @property
    def history(self) -> int:
        """H, frames of o_trans the network reads."""
        return self.in_mean.numel() // self.frame_dim

    def forward(self, o_trans: torch.Tensor) -> torch.Tensor:
        return self.body((o_trans - self.in_mean) / self.in_std) * self.out_std + self.out_mean
