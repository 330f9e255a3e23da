"""Reward terms of the paper's Table I, one function each, all batched over environments.

``reward = sum_k weight_k * dt * term_k`` with dt = 0.02 s (the table's "weight x dt").

Sign reading: Table I prints negative weights (-2e-2, -1e-2) on the two exp tracking terms.
An exp(-error) term lies in [0, 1] and is largest when tracking is perfect, so a negative
weight would reward *not* following the partner. We read the signs as a typo and use
**positive** weights +2e-2 and +1e-2 for force and torque tracking; every other weight is
used as printed.

Joint reading: the joint torque and joint DoF penalties sum over the 6 arm joints, the joints
the HL commands (the legs belong to the frozen LL). Over all 18 joints the walking legs alone
(sum qd^2 ~ 200 (rad/s)^2) would outweigh the force-tracking reward two to one.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from paint_data.task import CONTROL_DT_S, FORCE_GAIN_N_PER_M_S, TORQUE_GAIN_NM_PER_RAD_S

__all__ = ["RewardConfig", "RewardInputs", "REWARD_TERMS", "compute_rewards"]


@dataclass
class RewardConfig:
    """Weights (per second: multiplied by dt) and constants of the reward terms.

    Attributes:
        force_tracking: weight of exp(-||F/B_f - v_xy||^2 / sigma_f) (positive: see module doc).
        torque_tracking: weight of exp(-(tau/B_t - w_z)^2 / sigma_t).
        payload_height: weight of the squared excursion of the payload height outside
            [h_min, h_max] in the base frame.
        joint_torque: weight of sum of squared arm joint torques (N·m)^2.
        joint_dof: weight of sum qd^2 + 0.00025 qdd^2 over the arm joints.
        action: weight of sum (a_t - a_{t-1})^2 + 0.5 a_t^2 over the 9 normalised HL actions.
        termination: weight of the termination indicator (-50/dt, so -50 per termination).
        arm_posture: weight of ||q_arm - q_arm_default||_2 (rad).
        payload_tilt: weight of the payload's tilt from level beyond ``tilt_free_deg`` (rad):
            the angle between its z axis and the vertical, less the free band. Not in Table I
            (0 reproduces the table); the teacher trains with it to carry level
            (``TeacherConfig.payload_tilt_weight``).
        force_gain_n_per_mps: B_force (N per m/s).
        torque_gain_nm_per_radps: B_torque (N·m per rad/s).
        sigma_force: sigma_force ((m/s)^2).
        sigma_torque: sigma_torque ((rad/s)^2).
        height_min_m: h_min (m).
        height_max_m: h_max (m).
        tilt_free_deg: payload tilt the ``payload_tilt`` term does not penalise (deg).
    """

    force_tracking: float = 2.0e-2
    torque_tracking: float = 1.0e-2
    payload_height: float = -3.0e-3
    joint_torque: float = -2.0e-9
    joint_dof: float = -2.0e-4
    action: float = -2.0e-4
    termination: float = -50.0 / CONTROL_DT_S
    arm_posture: float = -3.0e-3
    payload_tilt: float = 0.0
    force_gain_n_per_mps: float = FORCE_GAIN_N_PER_M_S
    torque_gain_nm_per_radps: float = TORQUE_GAIN_NM_PER_RAD_S
    sigma_force: float = 0.25
    sigma_torque: float = 0.25
    height_min_m: float = 0.05
    height_max_m: float = 0.25
    tilt_free_deg: float = 0.0


@dataclass
class RewardInputs:
    """What the reward terms read, batched over n environments.

    Attributes:
        wrench: (n, 3) true partner wrench Fx, Fy (N), tau_z (N·m), heading frame.
        base_lin_vel: (n, 2) base linear velocity vx, vy in the heading frame (m/s).
        base_yaw_rate: (n,) base yaw rate (rad/s).
        payload_height: (n,) payload height in the base frame (m).
        joint_torque: (n, J) actuator torques (N·m).
        joint_vel: (n, J) joint velocities (rad/s).
        joint_acc: (n, J) joint accelerations (rad/s^2).
        action: (n, 9) normalised HL action a_t.
        prev_action: (n, 9) a_{t-1}.
        terminated: (n,) bool, fell or dropped the payload this step.
        arm_q: (n, 6) arm joint positions (rad).
        arm_default: (6,) default arm pose (rad).
        payload_tilt: (n,) angle between the payload's z axis and the vertical (rad).
    """

    wrench: np.ndarray
    base_lin_vel: np.ndarray
    base_yaw_rate: np.ndarray
    payload_height: np.ndarray
    joint_torque: np.ndarray
    joint_vel: np.ndarray
    joint_acc: np.ndarray
    action: np.ndarray
    prev_action: np.ndarray
    terminated: np.ndarray
    arm_q: np.ndarray
    arm_default: np.ndarray
    payload_tilt: np.ndarray


def force_tracking(x: RewardInputs, c: RewardConfig) -> np.ndarray:
    error = x.wrench[:, :2] / c.force_gain_n_per_mps - x.base_lin_vel
    return np.exp(-np.sum(error**2, axis=1) / c.sigma_force)


def torque_tracking(x: RewardInputs, c: RewardConfig) -> np.ndarray:
    error = x.wrench[:, 2] / c.torque_gain_nm_per_radps - x.base_yaw_rate
    return np.exp(-(error**2) / c.sigma_torque)


def payload_height(x: RewardInputs, c: RewardConfig) -> np.ndarray:
    h = x.payload_height
    return (np.maximum(0.0, c.height_min_m - h) + np.maximum(0.0, h - c.height_max_m)) ** 2


def joint_torque(x: RewardInputs, c: RewardConfig) -> np.ndarray:
    return np.sum(x.joint_torque**2, axis=1)


def joint_dof(x: RewardInputs, c: RewardConfig) -> np.ndarray:
    return np.sum(x.joint_vel**2 + 0.00025 * x.joint_acc**2, axis=1)


def action(x: RewardInputs, c: RewardConfig) -> np.ndarray:
    return np.sum((x.action - x.prev_action) ** 2 + 0.5 * x.action**2, axis=1)


def termination(x: RewardInputs, c: RewardConfig) -> np.ndarray:
    return x.terminated.astype(np.float64)


def arm_posture(x: RewardInputs, c: RewardConfig) -> np.ndarray:
    return np.linalg.norm(x.arm_q - x.arm_default, axis=1)


def payload_tilt(x: RewardInputs, c: RewardConfig) -> np.ndarray:
    return np.maximum(0.0, x.payload_tilt - np.radians(c.tilt_free_deg))


REWARD_TERMS = {
    "force_tracking": force_tracking,
    "torque_tracking": torque_tracking,
    "payload_height": payload_height,
    "joint_torque": joint_torque,
    "joint_dof": joint_dof,
    "action": action,
    "termination": termination,
    "arm_posture": arm_posture,
    "payload_tilt": payload_tilt,  # last: datasets recorded before it hold the first eight
}
assert set(REWARD_TERMS) <= {f.name for f in fields(RewardConfig)}


def compute_rewards(x: RewardInputs, config: RewardConfig, dt: float) -> tuple[np.ndarray, dict]:
    """Return the (n,) total reward and each weighted term ``{name: (n,)}`` for logging."""
    terms = {name: getattr(config, name) * dt * fn(x, config) for name, fn in REWARD_TERMS.items()}
    return sum(terms.values()), terms
