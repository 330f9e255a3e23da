"""Scripted policies: ``zero``, ``admittance`` (privileged physics check), ``damped-arm``
(the paper's proprioceptive baseline)."""

from __future__ import annotations

import numpy as np

from paint_data.errors import ConfigError
from paint_data.sim import spot_constants as spot
from paint_data.sim.env import TransportEnv
from paint_data.task import FORCE_GAIN_N_PER_M_S, TORQUE_GAIN_NM_PER_RAD_S

__all__ = ["ZeroPolicy", "AdmittancePolicy", "DampedArmPolicy"]

SHOULDER_XY = np.array([0.292, 0.0])  # m, arm_sh0 joint in the base frame (spot_primitive)


class ZeroPolicy:
    """Stand still with the arm at its default pose (all-zero normalised action)."""

    name = "zero"
    uses_privileged = False

    def __init__(self, env: TransportEnv):
        self.n, self.action_dim = env.rows, env.action_dim

    def reset(self, env_ids: np.ndarray) -> None:
        pass

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return np.zeros((obs["policy"].shape[0], self.action_dim))


class AdmittancePolicy:
    """Classical admittance on the *true* wrench: v = F / 40 (m/s), w = tau / 10 (rad/s).

    The arm holds its default pose (``legs``: it stays stowed). It reads the privileged
    ``wrench`` group, so it is a physics sanity check and a data-collection policy, not a
    deployable baseline.

    Args:
        env: the environment whose action scaling to use.
        force_gain_n_per_mps: N of force per m/s of commanded velocity.
        torque_gain_nm_per_radps: N·m of torque per rad/s of commanded yaw rate.
    """

    name = "admittance"
    uses_privileged = True

    def __init__(self, env: TransportEnv, force_gain_n_per_mps: float = FORCE_GAIN_N_PER_M_S,
                 torque_gain_nm_per_radps: float = TORQUE_GAIN_NM_PER_RAD_S):
        self.env = env
        self.gains = np.array([force_gain_n_per_mps, force_gain_n_per_mps,
                               torque_gain_nm_per_radps])

    def reset(self, env_ids: np.ndarray) -> None:
        pass

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        wrench = obs["wrench"].astype(np.float64)
        arm = np.broadcast_to(spot.ARM_DEFAULT, (wrench.shape[0], 6))
        return self.env.encode_action(wrench / self.gains, arm)  # legs: the arm is ignored


class DampedArmPolicy:
    """The paper's "Damped Arm" baseline: a compliant arm and an EE-displacement PD.

    The arm is put in a damping-like mode: its joint targets follow the measured joint
    positions, ``target = q_default + compliance * (q - q_default)``, so only
    ``(1 - compliance)`` of the actuator stiffness pulls it back and the partner can push it
    around. The displacement of the end effector from its nominal position (heading frame;
    forward kinematics of the arm joints, no wrench), taken as radial extension and arc length
    about the shoulder, drives a PD whose output is the base command, low-pass filtered:
    ``v = Kp d + Kd d'``, ``w = K_yaw * (ee_yaw - swing angle)``.

    Args:
        env: the environment (action scaling, nominal EE position).
        compliance: share of the arm's deflection kept in its targets, in [0, 1).
        kp_per_s: proportional gains (x, y) from EE displacement (m) to base velocity (m/s);
            anisotropic because the arm is far stiffer along x than about the shoulder.
        kd: derivative gain (m/s per m/s of EE displacement rate).
        k_yaw_per_s: gain from EE yaw relative to the base (rad) to yaw rate (rad/s).
        filter_alpha: first-order low-pass weight of the new command per 50 Hz step.
    """

    name = "damped-arm"
    uses_privileged = False

    def __init__(self, env: TransportEnv, compliance: float = 0.8,
                 kp_per_s: tuple[float, float] = (17.0, 0.6),
                 kd: float = 0.2, k_yaw_per_s: float = 2.0, filter_alpha: float = 0.2):
        if env.embodiment.arm_target_slice is None:
            raise ConfigError(f"damped-arm drives the arm, and the {env.embodiment.name!r} "
                              "embodiment has none; use admittance or a trained policy")
        self.env = env
        self.compliance, self.kp, self.kd = compliance, np.asarray(kp_per_s), kd
        self.k_yaw, self.alpha = k_yaw_per_s, filter_alpha
        self._nominal_radius = float(np.hypot(*(env.scene.grip_offset_base[:2] - SHOULDER_XY)))
        self._slices = env.critic_slices()
        self._command = np.zeros((env.rows, 3))

    def reset(self, env_ids: np.ndarray) -> None:
        self._command[env_ids] = 0.0

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        # The EE pose relative to the base is forward kinematics of measured joint angles; we
        # read it from the critic group instead of re-implementing the arm's kinematics.
        critic = obs["critic"].astype(np.float64)
        if self._command.shape[0] != critic.shape[0]:  # a team member sees only its rows
            self._command = np.zeros((critic.shape[0], 3))
        ee_pos = critic[:, self._slices["ee_pos"]]
        ee_vel = critic[:, self._slices["ee_vel"]]
        ee_yaw = critic[:, self._slices["ee_yaw"]][:, 0]
        newest = self.env.embodiment.newest_frame(obs["policy"])
        arm_q = self.env.embodiment.frame_channel(newest, ".pos").astype(np.float64)
        # Displacement in polar coordinates about the shoulder: the arm swings about sh0, so a
        # lateral push must not read as a pull backwards.
        rel = ee_pos[:, :2] - SHOULDER_XY
        radius, angle = np.hypot(rel[:, 0], rel[:, 1]), np.arctan2(rel[:, 1], rel[:, 0])
        displacement = np.stack([radius - self._nominal_radius,
                                 self._nominal_radius * angle], axis=1)
        raw = np.empty_like(self._command)
        raw[:, :2] = self.kp * displacement + self.kd * ee_vel[:, :2]
        raw[:, 2] = self.k_yaw * (ee_yaw - angle)  # wrist twist relative to the arm's swing
        self._command += self.alpha * (raw - self._command)
        arm = spot.ARM_DEFAULT + self.compliance * (arm_q - spot.ARM_DEFAULT)
        return self.env.encode_action(self._command, arm)
