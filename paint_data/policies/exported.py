"""A policy file behind the :class:`~paint_data.policies.base.Policy` interface (the file
format and its spec live in :mod:`paint_data.formats.policy_file`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paint_data.formats.onnx_spec import runtime_session
from paint_data.formats.policy_file import STATE_INPUT, STATE_OUTPUT, checked_spec, file_sha256

__all__ = ["ExportedPolicy"]


class ExportedPolicy:
    """A policy file behind the :class:`~paint_data.policies.base.Policy` interface.

    Acts with the Gaussian's mean; :meth:`distribution` gives mean and std (for DAgger
    labelling and the KL distillation targets). A filtered student's file carries its filter
    state per observation row: each call advances it one step, :meth:`reset` restarts rows.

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
        self._state: np.ndarray | None = None  # (rows, 3) a filtered student's, NaN: restart

    def reset(self, env_ids: np.ndarray) -> None:
        if self._state is not None:
            self._state[np.asarray(env_ids, dtype=int)] = np.nan

    def distribution(self, obs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """(n, action_dim) mean and std of the action Gaussian (normalised action units)."""
        feeds = {name: np.ascontiguousarray(obs[name][:, obs[name].shape[1] - width:],
                                            dtype=np.float32)
                 for name, width in self.spec.inputs.items() if name != STATE_INPUT}
        if not self.spec.stateful:
            mean, std = self._session.run(["action_mean", "action_std"], feeds)
            return mean.astype(np.float64), std.astype(np.float64)
        rows = len(feeds["policy"])
        if self._state is None or len(self._state) != rows:
            self._state = np.full((rows, 3), np.nan, dtype=np.float32)
        mean, std, self._state = self._session.run(
            ["action_mean", "action_std", STATE_OUTPUT], {**feeds, STATE_INPUT: self._state})
        return mean.astype(np.float64), std.astype(np.float64)

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return np.clip(self.distribution(obs)[0], -1.0, 1.0)
