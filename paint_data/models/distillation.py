"""The distillation algorithm of the student: its training data, its losses and its fit loop.

Per frame the student's Gaussian is compared with the teacher's stored in the dataset
(``teacher.action_mean`` / ``teacher.action_std``): the closed-form KL(pi_S || pi_T) for the
``kl`` objective (PAINT), the squared error of the means for ``mse`` (BC distillation). A
jointly trained estimator adds Eq. 8, the squared error of beta_est to the true wrench; its
output is detached before the actor, so the KL term does not pull it away from the wrench.

A filtered student's actor reads the low-pass of its estimates over each episode
(:mod:`paint_data.lowpass`), state no single frame holds: :meth:`DistillationData.refresh_filtered`
runs the estimator over every frame and filters each episode, before every epoch (the estimator
changes while it is trained jointly), and the actor trains on those filtered estimates.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import torch

from paint_data.datasets.writer import DatasetError
from paint_data.lowpass import episode_lowpass
from paint_data.models.early_stopping import EarlyStopping
from paint_data.models.estimator_data import EstimatorData
from paint_data.models.student_config import StudentConfig
from paint_data.networks.gaussian import gaussian_kl
from paint_data.networks.student_actor import StudentActor

__all__ = ["DistillationData", "distillation_losses", "fit_student", "MEAN_KEY", "STD_KEY"]

MEAN_KEY, STD_KEY = "teacher.action_mean", "teacher.action_std"


class DistillationData:
    """The student's training frames: o_trans windows (read lazily), the teacher's Gaussian
    per frame and the true wrench.

    Args:
        roots: dataset directories; each must hold the teacher's labels (collected with a
            teacher acting or with ``--label-teacher PATH``), else DatasetError.
        history: H frames of the o_trans windows.
        target: what the jointly trained estimator learns (``estimator_data.TARGETS``).

    Attributes:
        data: the frames as :class:`EstimatorData` (windows, wrench, episodes).
        teacher_mean, teacher_std: (n, action_dim) float32, the teacher's Gaussian.
        windows: the lazy (n, H, frame_dim) o_trans windows of every frame.
        splits: ``train`` and ``val`` frame indices (10 % of the episodes for validation,
            seed 0; with 10 episodes or fewer both are every frame).
        filtered: (n, 3) float32 a filtered student's filtered estimate per frame (after
            :meth:`refresh_filtered`), else None.
    """

    def __init__(self, roots, history: int, target: str = "intent"):
        self.data = EstimatorData(roots, history, target=target)
        columns = []
        for key in (MEAN_KEY, STD_KEY):
            if any(key not in s.table.column_names for s in self.data.sources):
                bad = next(s.root for s in self.data.sources
                           if key not in s.table.column_names)
                raise DatasetError(f"{bad} has no {key!r}: collect it with a teacher acting or "
                                   "with --label-teacher PATH")
            columns.append(np.concatenate([np.asarray(s.column(key), dtype=np.float32)
                                           for s in self.data.sources]))
        self.teacher_mean, self.teacher_std = columns
        self.windows = self.data.windows(np.arange(len(self.data)))  # lazy o_trans windows
        self.splits = self.data.split(0.1, 0.0, seed=0) if len(self.data.episodes) > 10 else \
            {"train": np.arange(len(self.data)), "val": np.arange(len(self.data))}
        self.filtered: np.ndarray | None = None

    def refresh_filtered(self, model: StudentActor, chunk: int = 65_536) -> bool:
        """Set ``filtered`` to ``model``'s estimates of every frame through its low-pass,
        restarted at each episode's first frame; False (nothing done) for an unfiltered
        student."""
        if not model.estimate_lowpass_s:
            return False
        estimates = np.empty((len(self.data), 3), dtype=np.float32)
        was_training = model.training
        model.eval()
        with torch.no_grad():
            for begin in range(0, len(estimates), chunk):
                index = np.arange(begin, min(begin + chunk, len(estimates)))
                x = torch.from_numpy(self.windows[index].reshape(len(index), -1))
                estimates[index] = model.estimate(x).numpy()
        model.train(was_training)
        self.filtered = episode_lowpass(estimates, self.data.episode_index,
                                        model.estimate_gain)
        return True

    def batch(self, index: np.ndarray):
        """(o_trans (n, H * frame_dim), teacher mean, teacher std, wrench, filtered estimate
        or None) tensors of the frames ``index``."""
        x = self.windows[index].reshape(len(index), -1)
        filtered = None if self.filtered is None else torch.from_numpy(self.filtered[index])
        return (torch.from_numpy(x), torch.from_numpy(self.teacher_mean[index]),
                torch.from_numpy(self.teacher_std[index]),
                torch.from_numpy(self.data.wrench[index].astype(np.float32)), filtered)


def distillation_losses(model: StudentActor, batch, objective: str, train_estimator: bool):
    """(main loss, estimator loss) of ``model`` on a :meth:`DistillationData.batch`.

    The main loss is the mean KL (``objective`` ``kl``) or mean squared error of the means
    (``mse``); the estimator loss is Eq. 8 when ``train_estimator``, else zero.
    """
    policy, mean_t, std_t, wrench, filtered = batch
    beta = None
    est_loss = torch.zeros(())
    if model.estimator is not None:
        beta = model.estimate(policy)
        if train_estimator:
            est_loss = ((beta - wrench) ** 2).sum(dim=1).mean()  # Eq. 8
        beta = beta.detach() if filtered is None else filtered
    mean_s, std_s = model(policy, beta)
    if objective == "kl":
        main = gaussian_kl(mean_s, std_s, mean_t, std_t).mean()
    else:
        main = ((mean_s - mean_t) ** 2).sum(dim=1).mean()
    return main, est_loss


def fit_student(model: StudentActor, frames: DistillationData, config: StudentConfig,
                epochs: int, train_estimator: bool, rng: np.random.Generator,
                progress: Callable[[str, int, dict], None] | None = None,
                phase: str = "offline") -> list[dict]:
    """Fit ``model`` to ``frames`` with Adam, early stopping on the validation loss.

    Args:
        model: the student; its estimator's parameters are trained only with
            ``train_estimator`` (Eq. 8, weighted by ``config.estimator_weight``).
        frames: the training data.
        config: the run (``objective``, ``learning_rate``, ``batch_size``, ``patience``,
            ``estimator_weight``).
        epochs: most epochs.
        train_estimator: train the estimator jointly.
        rng: order of the training frames and the validation pick (at most 20,000 frames).
        progress: called with (phase, epoch, record) after each epoch.
        phase: the name recorded with each epoch.

    Returns:
        one record per epoch (phase, epoch, train_loss, val_loss, val_estimator_loss,
        seconds); ``model`` is left with the weights of the best validation loss.
    """
    params = [p for n, p in model.named_parameters() if p.requires_grad and
              (train_estimator or not n.startswith("estimator."))]
    optimiser = torch.optim.Adam(params, lr=config.learning_rate)
    train, val = frames.splits["train"], frames.splits["val"]
    val_pick = np.sort(rng.choice(val, min(len(val), 20_000), replace=False))
    val_batch = frames.batch(val_pick)
    curve, stopper = [], EarlyStopping(config.patience)
    for epoch in range(epochs):
        started = time.perf_counter()
        if frames.refresh_filtered(model):
            val_batch = frames.batch(val_pick)
        model.train()
        order = rng.permutation(train)
        total = 0.0
        for begin in range(0, len(order), config.batch_size):
            index = np.sort(order[begin:begin + config.batch_size])
            main, est = distillation_losses(model, frames.batch(index), config.objective,
                                            train_estimator)
            loss = main + config.estimator_weight * est
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            total += float(main.detach()) * len(index)
        model.eval()
        with torch.no_grad():
            val_main, val_est = distillation_losses(model, val_batch, config.objective,
                                                    train_estimator)
        record = {"phase": phase, "epoch": epoch + 1, "train_loss": total / len(order),
                  "val_loss": float(val_main), "val_estimator_loss": float(val_est),
                  "seconds": time.perf_counter() - started}
        curve.append(record)
        if progress is not None:
            progress(phase, epoch + 1, record)
        if stopper.update(record["val_loss"], model, epoch + 1):
            break
    stopper.restore(model)
    return curve
