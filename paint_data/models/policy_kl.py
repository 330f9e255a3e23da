"""The KL of the PPO actor to a reference teacher policy, as an extra PPO loss term.

rsl_rl's PPO has one hook for an extra actor loss, its symmetry extension (``augment_batch``,
``compute_loss``, ``use_mirror_loss``, ``mirror_loss_coeff``); :class:`TeacherKLLoss` fills it,
so rsl_rl logs the term as ``symmetry``. Used by RL fine-tuning (Eq. 9, KL to the teacher) and
by a teacher run that stays anchored to the policy it started from (``--init-teacher`` with
``init_kl_weight``).
"""

from __future__ import annotations

import numpy as np
import torch

from paint_data.networks.gaussian import gaussian_kl

__all__ = ["TeacherKLLoss"]


class TeacherKLLoss:
    """lambda_KL * mean KL(pi_S || pi_T) over a PPO minibatch, in rsl_rl's extra-loss slot.

    With ``mask_group``, each sample's KL is multiplied by that observation group's (n, 1)
    value before the mean (0: not anchored), or with ``invert_mask`` by 1 minus it, so an
    anchored sample weighs lambda_KL / n as without a mask."""

    use_mirror_loss = True

    def __init__(self, teacher, weight: float, mask_group: str | None = None,
                 invert_mask: bool = False):
        self.teacher, self.mirror_loss_coeff, self.mask_group = teacher, weight, mask_group
        self.invert_mask = invert_mask
        self.last_mean_kl = 0.0

    def augment_batch(self, batch, original_batch_size: int) -> None:
        pass  # no data augmentation: only the loss slot is used

    def compute_loss(self, actor, batch, original_batch_size: int) -> torch.Tensor:
        mean_s, std_s = (p[:original_batch_size] for p in actor.output_distribution_params)
        obs = batch.observations[:original_batch_size]
        mean_t, std_t = self.teacher.distribution(
            {name: obs[name].numpy() for name in self.teacher.spec.inputs})
        kl = gaussian_kl(mean_s, std_s, torch.from_numpy(mean_t.astype(np.float32)),
                         torch.from_numpy(std_t.astype(np.float32)))
        if self.mask_group is not None:
            mask = obs[self.mask_group][:, 0]
            kl = kl * (1.0 - mask if self.invert_mask else mask)
        kl = kl.mean()
        self.last_mean_kl = float(kl.detach())
        return kl
