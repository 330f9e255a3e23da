"""The paper's Table II metrics (DESIGN.md §2) from recorded trajectories.

All averages run over the steps an episode was alive; SI units throughout.

    lin_tracking_error   mean ||F_xy / 40 - v_base,xy||                 (m/s)
    ang_tracking_error   mean |tau_z / 10 - w_base|                      (rad/s)
    ee_force             mean ||f_ee,xy + F_xy|| in the hold phase      (N)
    ee_torque            mean |tau_ee,z + tau_z| in the hold phase       (N·m)
    ee_force_total       mean ||f_ee|| in the hold phase (the raw magnitude)   (N)
    ee_torque_total      mean ||tau_ee|| in the hold phase (the raw magnitude) (N·m)
    intent_alignment     mean cos(F_xy, v_ee,xy) where ||F_xy|| >= 5 N (the paper's)
    alignment_ceiling    what an exact follower (v_base = F/40, w = tau/10) scores on
                         intent_alignment on the same steps: cos(F_xy, F_xy/40 + w x r_ee)
                         with the measured grip offset r_ee; below 1 whenever the intent
                         holds a yaw torque, because turning swings the gripper sideways
    base_alignment       mean cos(F_xy, v_base,xy) on the same steps: does the robot
                         itself go where it is pushed (1 for an exact follower)
    fall_rate            share of episodes that fell, dropped the payload or went unstable
    payload_tilt_deg     mean payload tilt from level                    (deg)
    force_est_error      mean |F_hat - F| over x and y (when an estimator ran)   (N)
    torque_est_error     mean |tau_hat - tau| (when an estimator ran)            (N·m)

E.E. force and torque, as decided for Table II (DESIGN.md, issue 13): the paper's "magnitude
of the force exerted by the end-effector on the payload during steady-state transport" is read
as the planar force the gripper exerts *beyond the reaction to the partner's intent*: f_ee is
the force the gripper applies to the payload (rotated into the heading frame), F the intent
the partner applies, so f_ee,xy + F_xy is, by Newton, the payload's own planar inertial force
plus whatever the robot pushes against its partner; a robot that follows exactly leaves only
the first. E.E. torque likewise: the gripper's yaw moment about its grip beyond the intent's
tau_z (which is expressed about the grasp). The raw magnitudes, which a robot that merely
resists the push also scores low on, stay as ``ee_force_total`` / ``ee_torque_total``.

The hold phase is every step whose intent wrench has been constant for at least
``HOLD_SETTLE_S`` (:func:`paint_data.task.hold_mask`; for ``ramp-hold-ramp``: the plateau
after its first second). Gains, the hold phase and the estimation error have their one home
in :mod:`paint_data.task`.
"""

from __future__ import annotations

import numpy as np

from paint_data.eval.rollout import Trajectory
from paint_data.sim.math3d import world_to_heading
from paint_data.task import (
    CONTROL_DT_S,
    FORCE_GAIN_N_PER_M_S,
    HOLD_SETTLE_S,
    MIN_ALIGNMENT_FORCE_N,
    TORQUE_GAIN_NM_PER_RAD_S,
    estimation_error,
    hold_mask,
)

__all__ = ["episode_metrics", "episode_standard_errors", "standard_errors", "METRIC_NAMES",
           "ESTIMATION_METRIC_NAMES"]

METRIC_NAMES = ("lin_tracking_error", "ang_tracking_error", "ee_force", "ee_torque",
                "ee_force_total", "ee_torque_total", "intent_alignment", "alignment_ceiling",
                "base_alignment", "fall_rate", "payload_tilt_deg")
ESTIMATION_METRIC_NAMES = ("force_est_error", "torque_est_error")
FAILURES = ("fall", "payload_drop", "unstable")


def _masked_mean(values: np.ndarray, mask: np.ndarray) -> float:
    return float(values[mask].mean()) if mask.any() else float("nan")


def _cosine(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cosine between the last-axis vectors of ``a`` and ``b`` (0 where either is zero)."""
    norms = np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1)
    return np.sum(a * b, axis=-1) / np.maximum(norms, 1e-9)


def episode_metrics(traj: Trajectory, dt: float = CONTROL_DT_S,
                    force_gain: float = FORCE_GAIN_N_PER_M_S,
                    torque_gain: float = TORQUE_GAIN_NM_PER_RAD_S,
                    min_force_n: float = MIN_ALIGNMENT_FORCE_N, settle_s: float = HOLD_SETTLE_S,
                    episodes: np.ndarray | None = None) -> dict:
    """Table II metrics over the episodes ``episodes`` (indices; all when None)."""
    select = np.arange(traj.alive.shape[1]) if episodes is None else np.asarray(episodes)
    alive = traj.alive[:, select]
    wrench = traj.wrench[:, select]
    twist = traj.base_twist[:, select]
    lin = np.linalg.norm(wrench[..., :2] / force_gain - twist[..., :2], axis=-1)
    ang = np.abs(wrench[..., 2] / torque_gain - twist[..., 2])
    hold = hold_mask(wrench, dt, settle_s) & alive
    force_xy = wrench[..., :2]
    grip_force, grip_torque = traj.ee_force[:, select], traj.ee_torque[:, select]
    grip_force_heading = world_to_heading(grip_force.reshape(-1, 3),
                                          traj.base_yaw[:, select].reshape(-1)).reshape(
                                              grip_force.shape)
    ee_force = np.linalg.norm(grip_force_heading[..., :2] + force_xy, axis=-1)
    ee_torque = np.abs(grip_torque[..., 2] + wrench[..., 2])
    offset = traj.ee_offset[:, select]
    yaw_rate = wrench[..., 2:3] / torque_gain
    ideal_v_ee = force_xy / force_gain + yaw_rate * np.stack([-offset[..., 1], offset[..., 0]],
                                                             axis=-1)
    aligned = alive & (np.linalg.norm(force_xy, axis=-1) >= min_force_n)
    failed = np.array([traj.reason[i] in FAILURES for i in select])
    metrics = {
        "lin_tracking_error": _masked_mean(lin, alive),
        "ang_tracking_error": _masked_mean(ang, alive),
        "ee_force": _masked_mean(ee_force, hold),
        "ee_torque": _masked_mean(ee_torque, hold),
        "ee_force_total": _masked_mean(np.linalg.norm(grip_force, axis=-1), hold),
        "ee_torque_total": _masked_mean(np.linalg.norm(grip_torque, axis=-1), hold),
        "intent_alignment": _masked_mean(_cosine(force_xy, traj.ee_velocity[:, select, :2]),
                                         aligned),
        "alignment_ceiling": _masked_mean(_cosine(force_xy, ideal_v_ee), aligned),
        "base_alignment": _masked_mean(_cosine(force_xy, twist[..., :2]), aligned),
        "fall_rate": float(failed.mean()) if failed.size else float("nan"),
        "payload_tilt_deg": _masked_mean(traj.payload_tilt_deg[:, select], alive),
    }
    if traj.estimated_wrench is not None:
        force_error, torque_error = estimation_error(traj.estimated_wrench[:, select], wrench)
        metrics["force_est_error"] = _masked_mean(force_error, alive)
        metrics["torque_est_error"] = _masked_mean(torque_error, alive)
    return metrics


def episode_standard_errors(traj: Trajectory, dt: float = CONTROL_DT_S, **kwargs) -> dict:
    """Standard error over episodes of each :func:`episode_metrics` value.

    Each episode is scored on its own and the spread of those scores gives
    ``std / sqrt(n)`` (``fall_rate``: the binomial ``sqrt(p (1 - p) / n)``); episodes where a
    metric is undefined (no hold phase, no push above ``min_force_n``) are left out of it.
    """
    n = traj.alive.shape[1]
    scores = [episode_metrics(traj, dt, episodes=[i], **kwargs) for i in range(n)]
    return standard_errors(scores, list(scores[0]), binomial=("fall_rate",))


def standard_errors(scores: list[dict], names, binomial: tuple[str, ...] = ()) -> dict:
    """Standard error over episodes of each metric in ``names``, from per-episode ``scores``:
    ``std / sqrt(n)`` over the episodes where it is defined; for the rates in ``binomial``
    ``sqrt(p (1 - p) / n)``."""
    errors = {}
    for name in names:
        values = np.array([s[name] for s in scores], dtype=float)
        values = values[np.isfinite(values)]
        if name in binomial:
            p = float(values.mean()) if values.size else float("nan")
            errors[name] = float(np.sqrt(p * (1.0 - p) / max(values.size, 1)))
        else:
            errors[name] = (float(values.std(ddof=1) / np.sqrt(values.size))
                            if values.size > 1 else float("nan"))
    return errors
