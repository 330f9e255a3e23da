"""An intent estimator in the loop: a policy that sees the estimated wrench, not the true one.

``EstimatedIntentPolicy`` runs an estimator file on the last H frames of the ``policy``
observation (o_trans) every step and hands the wrapped policy the observation with its
``wrench`` group replaced by the estimate. A privileged policy (the teacher, admittance) thereby
becomes deployable — it reads proprioception only — and its closed-loop behaviour shows what
the estimation error costs. The last estimate is kept in ``last_estimate`` for recording
(``collect``) and the online estimation errors (``eval``).

    policy = EstimatedIntentPolicy(make_policy("teacher:teacher.onnx", env),
                                   load_estimator("estimator.onnx"), env)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paint_data.errors import ConfigError
from paint_data.sim.env import FRAME_DIM

__all__ = ["EstimatedIntentPolicy", "with_estimator"]


class EstimatedIntentPolicy:
    """Wrap ``policy`` so its ``wrench`` input is the estimator's output.

    Args:
        policy: any policy (its ``wrench`` group, if it reads one, becomes the estimate).
        estimator: an estimator with ``history`` and ``predict_flat`` (an estimator file).
        env: the environment (its o_trans history must be at least the estimator's H).

    Attributes:
        last_estimate: (n, 3) Fx, Fy (N), tau_z (N·m) of the last ``act`` call.
    """

    def __init__(self, policy, estimator, env):
        if estimator.history > env.config.history:
            raise ConfigError(f"the estimator reads H={estimator.history} frames but the "
                              f"environment keeps H={env.config.history}; pass --history "
                              f"{estimator.history} or more")
        self.policy, self.estimator = policy, estimator
        self.name = f"{policy.name}+estimator:{Path(str(estimator.path)).name}"
        self.uses_privileged = False
        self.last_estimate = np.zeros((env.n, 3))
        self._width = estimator.history * FRAME_DIM

    def reset(self, env_ids: np.ndarray) -> None:
        self.policy.reset(env_ids)

    def _estimated_obs(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        estimate = self.estimator.predict_flat(obs["policy"][:, -self._width:])
        self.last_estimate = estimate
        return {**obs, "wrench": estimate.astype(np.float32)}

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return self.policy.act(self._estimated_obs(obs))

    def distribution(self, obs: dict[str, np.ndarray]):
        return self.policy.distribution(self._estimated_obs(obs))


def with_estimator(policy, estimator_path: str | Path | None, env):
    """``policy`` unchanged when ``estimator_path`` is None, else wrapped with the file."""
    if estimator_path is None:
        return policy
    from paint_data.models.estimator_file import load_estimator

    return EstimatedIntentPolicy(policy, load_estimator(estimator_path), env)
