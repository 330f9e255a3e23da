"""The paper's intent estimator: an MLP from the o_trans history to the planar wrench.

Input o_trans(H) (H frames of arm q, qd and previous arm command, 18 values each), output
beta_est = (Fx, Fy (N), tau_z (N·m)); hidden layers (128, 128, 128) with ELU as the paper's
actor; loss Eq. 8, the squared error of force and torque in physical units. Inputs are
standardised with training-set statistics and outputs scaled back inside the network
(:class:`WrenchNet`), so the exported file is self-contained.

    estimator = MLPEstimator(history=8).fit(x_train, y_train, x_val, y_val)
    wrench = estimator.predict({"observation.state": x_test})
    estimator.export("estimator.onnx", produced_by="...")

``x`` arrays are (n, H, 18) and may be lazy views (anything indexable by an integer array,
e.g. :class:`~paint_data.models.estimator_data.WindowView`): minibatches are gathered from
them one at a time.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import torch

from paint_data.datasets.schema import STATE_KEY
from paint_data.errors import ConfigError
from paint_data.formats.estimator_file import (
    EstimatorSpec,
    export_estimator,
    flat_batches,
    state_windows,
)
from paint_data.models.early_stopping import EarlyStopping
from paint_data.networks.mlp import WrenchNet, mlp
from paint_data.sim.embodiment import ARM, Embodiment, check_history_length, get_embodiment

__all__ = ["MLPEstimator", "WrenchNetEstimator", "input_statistics", "predict_windows"]


def input_statistics(x, y: np.ndarray, max_samples: int = 50_000, seed: int = 0):
    """Mean and std (floored at 1e-3 of the largest input std) of the flattened inputs and of
    the targets, from up to ``max_samples`` random training windows."""
    rng = np.random.default_rng(seed)
    pick = np.sort(rng.choice(len(x), min(len(x), max_samples), replace=False))
    sample = np.asarray(x[pick]).reshape(len(pick), -1)
    in_mean, in_std = sample.mean(0), sample.std(0)
    in_std = np.maximum(in_std, 1e-3 * in_std.max() + 1e-8)
    targets = np.asarray(y, dtype=np.float64)
    return in_mean, in_std, targets.mean(0), np.maximum(targets.std(0), 1e-6)


def predict_windows(net: WrenchNet, x, batch_size: int = 8192) -> np.ndarray:
    """(n, 3) outputs of ``net`` on (n, H, 18) windows, in batches."""
    net.eval()
    with torch.no_grad():
        out = [net(torch.from_numpy(b)).numpy() for b in flat_batches(x, batch_size)]
    return np.concatenate(out).astype(np.float64) if out else np.zeros((0, 3))


class WrenchNetEstimator:
    """``predict`` and ``export`` of an estimator whose fitted map is a ``WrenchNet``
    (``net_``); subclasses set ``kind``, ``history`` and fit ``net_``."""

    kind: str
    history: int
    input_keys = (STATE_KEY,)

    embodiment: Embodiment = ARM

    @staticmethod
    def _check_history(history: int) -> None:
        check_history_length(history)

    def _set_embodiment(self, name: str) -> None:
        """Read windows of embodiment ``name``'s o_trans frame (``arm``: 18 values, ``legs``:
        36); its contract is written into the exported file."""
        self.embodiment = get_embodiment(name)

    def _check_windows(self, x) -> None:
        if x.shape[1:] != (self.history, self.embodiment.frame_dim):
            raise ConfigError(f"expected (n, {self.history}, {self.embodiment.frame_dim}) "
                              f"windows, got {x.shape}")

    def predict(self, windows) -> np.ndarray:
        """(n, 3) Fx, Fy (N), tau_z (N·m) for ``{"observation.state": (n, H, 18)}`` (or the
        array itself)."""
        if not hasattr(self, "net_"):
            raise ConfigError("the estimator is not trained: call fit() first")
        return predict_windows(self.net_, state_windows(windows))

    def export(self, path, **spec_fields):
        """Write the trained network as an estimator file (see ``estimator_file``)."""
        return export_estimator(self.net_, path, EstimatorSpec(
            kind=self.kind, history=self.history, frame_dim=self.embodiment.frame_dim,
            contract=self.embodiment.contract(), **spec_fields))


def _flat(x, index: np.ndarray) -> torch.Tensor:
    batch = np.asarray(x[index], dtype=np.float32)
    return torch.from_numpy(batch.reshape(len(index), -1))


class MLPEstimator(WrenchNetEstimator):
    """MLP intent estimator with scikit-learn style ``fit`` / ``predict``.

    Args:
        history: H, frames per input window.
        hidden: hidden layer widths.
        epochs: most passes over the training windows.
        batch_size: windows per gradient step.
        learning_rate: Adam step size (cosine-decayed to 5 % over ``epochs``).
        weight_decay: AdamW weight decay.
        patience: stop after this many epochs without a better validation loss.
        seed: initial weights and minibatch order.
        threads: torch CPU threads (None leaves torch's default).
        embodiment: whose o_trans frame the windows hold (``arm`` or ``legs``).

    Attributes (after ``fit``):
        net_: the trained :class:`WrenchNet` (best validation epoch).
        history_: per-epoch ``train_loss``, ``val_loss`` (Eq. 8, N² + (N·m)²), seconds.
        best_epoch_: the epoch whose weights were kept.
        windows_per_s_: training windows gathered and fitted per second.
    """

    kind = "mlp"

    def __init__(self, history: int = 8, hidden: tuple[int, ...] = (128, 128, 128),
                 epochs: int = 60, batch_size: int = 512, learning_rate: float = 1e-3,
                 weight_decay: float = 0.0, patience: int = 8, seed: int = 0,
                 threads: int | None = None, embodiment: str = "arm"):
        self._check_history(history)
        self._set_embodiment(embodiment)
        if epochs < 1 or batch_size < 1:
            raise ConfigError(f"epochs and batch size must be >= 1, got {epochs}, {batch_size}")
        self.history, self.hidden, self.epochs = history, tuple(hidden), epochs
        self.batch_size, self.learning_rate = batch_size, learning_rate
        self.weight_decay, self.patience, self.seed, self.threads = (
            weight_decay, patience, seed, threads)

    def fit(self, x, y: np.ndarray, x_val=None, y_val: np.ndarray | None = None,
            progress: Callable[[int, dict], None] | None = None) -> MLPEstimator:
        """Train on (n, H, frame_dim) windows ``x`` and (n, 3) wrenches ``y``; early-stop on the
        validation windows when given. ``progress(epoch, record)`` is called per epoch."""
        self._check_windows(x)
        if self.threads:
            torch.set_num_threads(self.threads)
        torch.manual_seed(self.seed)
        rng = np.random.default_rng(self.seed)
        y = np.asarray(y, dtype=np.float32)
        stats = input_statistics(x, y, seed=self.seed)
        net = WrenchNet(mlp(self.embodiment.o_trans_width(self.history), self.hidden), *stats,
                        frame_dim=self.embodiment.frame_dim)
        optimiser = torch.optim.AdamW(net.parameters(), lr=self.learning_rate,
                                      weight_decay=self.weight_decay)
        schedule = torch.optim.lr_scheduler.CosineAnnealingLR(
            optimiser, T_max=self.epochs, eta_min=0.05 * self.learning_rate)
        target = torch.from_numpy(y)
        self.history_, stopper = [], EarlyStopping(self.patience)
        windows, fit_seconds = 0, 0.0
        for epoch in range(self.epochs):
            start = time.perf_counter()
            net.train()
            order = rng.permutation(len(x))
            total = 0.0
            for begin in range(0, len(order), self.batch_size):
                index = np.sort(order[begin:begin + self.batch_size])
                pred = net(_flat(x, index))
                loss = ((pred - target[index]) ** 2).sum(dim=1).mean()  # Eq. 8
                optimiser.zero_grad(set_to_none=True)
                loss.backward()
                optimiser.step()
                total += float(loss.detach()) * len(index)
            schedule.step()
            seconds = time.perf_counter() - start
            windows += len(order)
            fit_seconds += seconds
            record = {"epoch": epoch + 1, "train_loss": total / len(order), "seconds": seconds}
            if x_val is not None:
                record["val_loss"] = float(np.mean(np.sum(
                    (predict_windows(net, x_val) - np.asarray(y_val)) ** 2, axis=1)))
            self.history_.append(record)
            if progress is not None:
                progress(epoch + 1, record)
            if stopper.update(record.get("val_loss", record["train_loss"]), net, epoch + 1):
                break
        stopper.restore(net)
        self.best_epoch_ = stopper.best_epoch
        self.net_ = net.eval()
        self.windows_per_s_ = windows / max(fit_seconds, 1e-9)
        return self
