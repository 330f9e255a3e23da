"""A policy file behind the :class:`~paint_data.policies.base.Policy` interface (the file
format and its spec live in :mod:`paint_data.formats.policy_file`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paint_data.formats.onnx_spec import runtime_session
from paint_data.formats.policy_file import checked_spec, file_sha256

__all__ = ["ExportedPolicy"]


class ExportedPolicy:
    """A policy file behind the :class:`~paint_data.policies.base.Policy` interface.

    Acts with the Gaussian's mean; :meth:`distribution` gives mean and std (for DAgger
    labelling and the KL distillation targets).

    Args:
        path: the ``.onnx`` policy file.
        env: the environment it will act in (checked against the file's spec).
        kind: required kind (``teacher``/``student``), or None for either.
    """

    def __init__(self, path: str | Path, env, kind: str | None = None):
        self.path = Path(path)
        self.spec = checked_spec(self.path, kind, env.config)
        self.embodiment = env.embodiment
        self._session = runtime_session(self.path)
        self.name = f"{self.spec.kind}:{self.path.name}"
        self.uses_privileged = "wrench" in self.spec.inputs
        self.sha256 = file_sha256(self.path)

    def reset(self, env_ids: np.ndarray) -> None:
        pass

    def distribution(self, obs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """(n, action_dim) mean and std of the action Gaussian (normalised action units)."""
        feeds = {name: np.ascontiguousarray(obs[name][:, obs[name].shape[1] - width:],
                                            dtype=np.float32)
                 for name, width in self.spec.inputs.items()}
        mean, std = self._session.run(["action_mean", "action_std"], feeds)
        return mean.astype(np.float64), std.astype(np.float64)

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return np.clip(self.distribution(obs)[0], -1.0, 1.0)
