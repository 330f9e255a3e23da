"""The closed-form KL divergence of diagonal Gaussian policies (distillation, fine-tuning)."""

from __future__ import annotations

import torch

__all__ = ["gaussian_kl"]


def gaussian_kl(mean_s, std_s, mean_t, std_t) -> torch.Tensor:
    """KL(N(mean_s, std_s) || N(mean_t, std_t)) of diagonal Gaussians, summed over dims."""
    var_s, var_t = std_s ** 2, std_t ** 2
    return (torch.log(std_t / std_s) + (var_s + (mean_s - mean_t) ** 2) / (2 * var_t)
            - 0.5).sum(dim=-1)
