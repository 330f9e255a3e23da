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
        width = self.history * self.spec.frame_dim
        self._windows = np.zeros((buffer_windows, width), np.float32)
        self._wrenches = np.zeros((buffer_windows, 3), np.float32)
        self._filled = self._cursor = self._steps = 0
        self._optimiser = torch.optim.Adam(self.net.parameters(), lr=learning_rate)
        self._rng = np.random.default_rng(seed)
        self.updates_, self.loss_ = 0, float("nan")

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
        if self._steps % self.update_every == 0:
            self.update()

    def update(self) -> None:
        """``gradient_steps`` Adam steps on Eq. 8 over minibatches of the buffer (gradients on
        even inside rsl_rl's rollout, which collects under ``torch.inference_mode``)."""
        with torch.inference_mode(False), torch.enable_grad():
            self._update()

    def _update(self) -> None:
        self.net.train()
        losses = []
        for _ in range(self.gradient_steps):
            index = self._rng.integers(0, self._filled, min(self.batch_size, self._filled))
            pred = self.net(torch.from_numpy(self._windows[index]))
            loss = ((pred - torch.from_numpy(self._wrenches[index])) ** 2).sum(dim=1).mean()
            self._optimiser.zero_grad(set_to_none=True)
            loss.backward()
            self._optimiser.step()
            losses.append(float(loss.detach()))
        self.net.eval()
        self.updates_ += 1
        self.loss_ = float(np.mean(losses))

    def export(self, path: str | Path, produced_by: str) -> Path:
        """Write the current network as an estimator file (same H and contract as ``init``)."""
        spec = EstimatorSpec(kind=self.spec.kind, history=self.history,
                             frame_dim=self.spec.frame_dim, produced_by=produced_by,
                             dataset={"online": "the PPO run's own rollouts",
                                      "initialised_from": self.init},
                             metrics={"updates": self.updates_, "last_loss": self.loss_},
                             contract=self.spec.contract)
        return export_estimator(self.net, path, spec)
