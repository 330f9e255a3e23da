"""An intent estimator trained inside the PPO loop on the policy's own rollouts.

The paper's Force-Estimator baseline follows sources that train the force estimator *with* the
policy: supervised on the true wrench, on the states the current policy visits. A frozen
estimator fitted once on the teacher's data falls off the policy's state distribution as PPO
moves it (measured: 1.9 N offline, 15 N online). :class:`OnlineEstimator` keeps a replay
buffer of the latest (o_trans window, true wrench) pairs the rollouts produce and, after
every ``update_every`` environment steps (one PPO rollout), takes ``gradient_steps`` Adam steps
on Eq. 8 over minibatches drawn from it. The actor reads its output, so the estimate it
learns to act on is always the current estimator's.

It implements the estimator interface the rsl_rl adapter uses (``history``, ``predict_last``)
plus ``observe(o_trans, wrench)``, which :class:`paint_data.sim.vec_env.RslVecEnv` calls on
every step for estimators that have it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from paint_data.formats.estimator_file import (
    EstimatorSpec,
    export_estimator,
    read_estimator_spec,
    torch_estimator,
)

__all__ = ["OnlineEstimator"]


class OnlineEstimator:
    """A :class:`~paint_data.networks.mlp.WrenchNet` that keeps learning during PPO.

    Args:
        init: estimator file whose weights and input / output statistics start the network
            (an offline H-step MLP estimator; its statistics stay fixed).
        buffer_windows: most recent (window, wrench) pairs kept (oldest overwritten).
        update_every: environment steps between updates (rsl_rl's steps per rollout).
        gradient_steps: Adam steps per update.
        batch_size: windows per gradient step.
        learning_rate: Adam step size.
        seed: minibatch sampling.

    Attributes:
        net: the network being trained (evaluation mode between updates).
        history: H, frames of o_trans it reads.
        updates_: updates done so far.
        loss_: Eq. 8 loss (N² + (N·m)²) of the last update's minibatches, mean.
        consolidation_steps_: Adam steps of :meth:`consolidate` so far.
        updating: whether :meth:`observe` updates the network when due (False: it only
            stores, e.g. while the final policy fills a fresh buffer for :meth:`consolidate`).
    """

    def __init__(self, init: str | Path, buffer_windows: int = 65536, update_every: int = 24,
                 gradient_steps: int = 8, batch_size: int = 2048, learning_rate: float = 3e-4,
                 seed: int = 0):
        self.init = str(init)
        self.spec = read_estimator_spec(init)
        self.net = torch_estimator(init)
        self.embodiment = self.spec.embodiment
        self.history = self.spec.history
        self.update_every, self.gradient_steps = update_every, gradient_steps
        self.batch_size = batch_size
        self.reset_buffer(buffer_windows)
        self._steps = 0
        self.updating = True
        self._optimiser = torch.optim.Adam(self.net.parameters(), lr=learning_rate)
        self._rng = np.random.default_rng(seed)
        self.updates_, self.loss_ = 0, float("nan")
        self.consolidation_steps_ = 0

    def reset_buffer(self, windows: int) -> None:
        """Empty the buffer and make room for ``windows`` pairs."""
        width = self.history * self.spec.frame_dim
        self._windows = np.zeros((windows, width), np.float32)
        self._wrenches = np.zeros((windows, 3), np.float32)
        self._filled = self._cursor = 0

    def predict_last(self, o_trans: np.ndarray) -> np.ndarray:
        """(n, 3) wrench from the last H frames of (n, >= H * frame_dim) o_trans."""
        window = self.embodiment.last_frames(o_trans, self.history)
        with torch.no_grad():
            return self.net(torch.from_numpy(np.ascontiguousarray(
                window, dtype=np.float32))).numpy().astype(np.float64)

    def observe(self, o_trans: np.ndarray, wrench: np.ndarray) -> None:
        """Store one step's (n, ...) windows with the true (n, 3) wrench; update when due."""
        window = self.embodiment.last_frames(o_trans, self.history)
        slots = (self._cursor + np.arange(len(window))) % len(self._windows)
        self._windows[slots] = window
        self._wrenches[slots] = wrench
        self._cursor = int(slots[-1] + 1) % len(self._windows)
        self._filled = min(self._filled + len(window), len(self._windows))
        self._steps += 1
        if self.updating and self._steps % self.update_every == 0:
            self.update()

    def update(self) -> None:
        """``gradient_steps`` Adam steps on Eq. 8 over minibatches of the buffer."""
        self.loss_ = float(np.mean(self._adam_steps(self.gradient_steps)))
        self.updates_ += 1

    def consolidate(self, gradient_steps: int) -> float:
        """``gradient_steps`` Adam steps over the buffer, the step size decaying linearly
        from the estimator's to 0; returns the mean Eq. 8 loss of the last tenth of them.

        Run once the policy is final and has filled the buffer with its own windows: the
        in-loop updates chase a moving policy, this fits the estimator to the one it serves.
        """
        groups = self._optimiser.param_groups
        base = [group["lr"] for group in groups]

        def decay(k: int) -> None:
            for group, lr in zip(groups, base):
                group["lr"] = lr * (1.0 - k / gradient_steps)

        losses = self._adam_steps(gradient_steps, decay)
        decay(0)  # the step size back where it was
        self.consolidation_steps_ += gradient_steps
        self.loss_ = float(np.mean(losses[-max(1, gradient_steps // 10):]))
        return self.loss_

    def buffer_loss(self, batch_size: int = 65536) -> float:
        """Eq. 8 loss (N² + (N·m)²) of the current network over the whole buffer, mean."""
        total = 0.0
        with torch.no_grad():
            for start in range(0, self._filled, batch_size):
                rows = slice(start, min(start + batch_size, self._filled))
                total += float(self._loss(rows).sum())
        return total / max(self._filled, 1)

    def _loss(self, rows) -> torch.Tensor:
        """Eq. 8 loss of each buffer row in ``rows`` (an index array or a slice)."""
        pred = self.net(torch.from_numpy(self._windows[rows]))
        return ((pred - torch.from_numpy(self._wrenches[rows])) ** 2).sum(dim=1)

    def _adam_steps(self, count: int, before_step=None) -> list[float]:
        """``count`` Adam steps on minibatches of the buffer; their losses (gradients on even
        inside rsl_rl's rollout, which collects under ``torch.inference_mode``)."""
        losses = []
        with torch.inference_mode(False), torch.enable_grad():
            self.net.train()
            for k in range(count):
                if before_step is not None:
                    before_step(k)
                index = self._rng.integers(0, self._filled, min(self.batch_size, self._filled))
                loss = self._loss(index).mean()
                self._optimiser.zero_grad(set_to_none=True)
                loss.backward()
                self._optimiser.step()
                losses.append(float(loss.detach()))
            self.net.eval()
        return losses

    def export(self, path: str | Path, produced_by: str) -> Path:
        """Write the current network as an estimator file (same H and contract as ``init``)."""
        spec = EstimatorSpec(kind=self.spec.kind, history=self.history,
                             frame_dim=self.spec.frame_dim, produced_by=produced_by,
                             dataset={"online": "the PPO run's own rollouts",
                                      "initialised_from": self.init},
                             metrics={"updates": self.updates_, "last_loss": self.loss_,
                                      "consolidation_steps": self.consolidation_steps_},
                             contract=self.spec.contract)
        return export_estimator(self.net, path, spec)
