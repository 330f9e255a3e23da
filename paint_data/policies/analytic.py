"""The analytic estimator (paper Eq. 3-4, :class:`~paint_data.estimators.analytic_estimator.
AnalyticEstimator`) in the loop: ``--estimator analytic[:H]``.

It needs no training and no file: MuJoCo's model of the arm turns the last H frames of
o_trans (arm joint state and commands) and the base pose (a state estimator's output on a
real robot; here the simulator's) into the wrench through the robot's own grasp. That wrench
is what a team robot's teacher reads (``EnvConfig.team_wrench: received``), so the estimate is
the same physics in a team as alone, where learned estimators of single-robot data are not
(docs/teams.md, "An eighth probe"). Arm embodiment only.

    policy = with_estimator(make_policy("teacher:teacher.onnx", env), "analytic:4", env)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paint_data.errors import ConfigError
from paint_data.estimators.analytic_estimator import AnalyticEstimator
from paint_data.formats.estimator_file import EstimatorSpec
from paint_data.sim.embodiment import ARM, check_history_length

__all__ = ["OnlineAnalyticEstimator", "analytic_history", "ANALYTIC",
           "DEFAULT_ANALYTIC_HISTORY"]

ANALYTIC = "analytic"
DEFAULT_ANALYTIC_HISTORY = 4
"""H of ``--estimator analytic``: the shortest window that held teams (the eighth probe; a
longer window averages more noise away and adds lag inside the teammate loop)."""


def analytic_history(spec) -> int | None:
    """H of an ``--estimator`` value naming the analytic estimator (``analytic`` or
    ``analytic:H``), None for anything else (a file); ConfigError for a bad H."""
    text = str(spec)
    if text != ANALYTIC and not text.startswith(ANALYTIC + ":"):
        return None
    frames = text.partition(":")[2]
    if not frames:
        return DEFAULT_ANALYTIC_HISTORY
    if not frames.isdigit():
        raise ConfigError(f"--estimator {text!r}: write analytic or analytic:H, H a whole "
                          "number of frames (e.g. analytic:4)")
    history = int(frames)
    if history < 2:
        raise ConfigError(f"--estimator {text!r}: the analytic estimator needs H >= 2 frames "
                          "(it differentiates the joint velocities)")
    check_history_length(history, "--estimator analytic:H")
    return history


class OnlineAnalyticEstimator:
    """The estimator interface of an estimator file (``spec``, ``history``, ``path``,
    ``predict_last``) for the analytic model, batched over ``env``'s robot rows.

    It keeps each row's last H base poses from ``env.snapshot`` (read once per call, after the
    step that produced the observation); :meth:`reset` restarts rows, whose first windows then
    see a base at rest.

    Args:
        env: the environment whose rows it estimates for (arm embodiment, H frames of o_trans).
        history: H, frames per window (>= 2).
    """

    def __init__(self, env, history: int = DEFAULT_ANALYTIC_HISTORY):
        if env.config.embodiment != ARM.name:
            raise ConfigError(f"--estimator analytic models the arm; this environment's "
                              f"embodiment is {env.config.embodiment!r}")
        self.env, self.history = env, history
        self.path = Path(f"{ANALYTIC}:{history}")
        self.spec = EstimatorSpec(kind=ANALYTIC, history=history, frame_dim=ARM.frame_dim,
                                  produced_by="paper Eq. 3-4 on MuJoCo's arm model",
                                  contract=ARM.contract())
        self._model = AnalyticEstimator(history=history, dt=env.dt)
        self._poses: np.ndarray | None = None  # (rows, H, 7) base position and quaternion
        self._fresh = np.ones(env.rows, dtype=bool)

    def reset(self, rows: np.ndarray) -> None:
        self._fresh[np.asarray(rows, dtype=int)] = True

    def _base_poses(self, rows: int) -> np.ndarray:
        snapshot = self.env.snapshot
        pose = np.concatenate([snapshot.base_pos, snapshot.base_quat], axis=-1).reshape(rows, 7)
        if self._poses is None or len(self._poses) != rows:
            self._poses = np.repeat(pose[:, None], self.history, axis=1)
            self._fresh = np.zeros(rows, dtype=bool)
        self._poses[:, :-1] = self._poses[:, 1:]
        self._poses[:, -1] = pose
        self._poses[self._fresh] = pose[self._fresh][:, None]
        self._fresh[:] = False
        return self._poses

    def predict_last(self, o_trans: np.ndarray) -> np.ndarray:
        """(n, 3) Fx, Fy (N), tau_z (N·m) through each row's grasp, heading frame, from the
        last H frames of (n, >= H * frame_dim) o_trans and the rows' base poses."""
        rows = o_trans.shape[0]
        state = ARM.last_frames(o_trans, self.history).reshape(rows, self.history,
                                                                ARM.frame_dim)
        return self._model.predict({"observation.state": state.astype(np.float64),
                                    "observation.base.pose": self._base_poses(rows)})
