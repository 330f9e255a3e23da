"""The analytic residual estimator of the paper's Eq. 3-4: intent from the arm's dynamics model.

For the arm joints q (6), Eq. 3 reads M(q) q̈ + C(q, q̇) q̇ + g(q) = τ + Jᵀ w, with the PD
torque τ = Kp (a_arm - q) - Kd q̇ from the joint state and the arm command. The residual
r = M q̈ + C q̇ + g - τ equals Jᵀ w, and w = (Jᵀ)⁺ r (Eq. 4) is the wrench the payload exerts
on the hand at the grip site. Quasi-statically its planar part is the partner's intent
(Fx, Fy, tau_z) expressed at the grasp point (the payload's weight is vertical and adds no yaw
moment); the payload's own inertia is the part the model does not know.

The model terms come from MuJoCo: the scene's robot with every constraint disabled, the arm
rows of ``mj_inverse`` (M q̈ + bias - passive damping), and the grip-site Jacobian over the arm
dofs. The arm rows of M and of the bias couple only to the floating base (the legs are other
branches of the tree), so the base pose, velocity and acceleration are needed as well; they
come from finite differences of the recorded base pose (a state estimator's output on a real
robot). Joint friction loss (0.5 N·m per arm joint in the model) is not modelled.

Over a window of H frames each consecutive pair (k-1, k) gives one estimate, evaluated at the
pair's midpoint with q̈ = (q̇_k - q̇_{k-1}) / dt, and the window's estimate is their mean, so
a longer history low-passes the (noisy) differentiated signals. H = 1 is the static estimate
(q̈ = 0, base at rest).

    estimator = AnalyticEstimator(history=8)                 # exact model
    perturbed = AnalyticEstimator(history=8, link_mass_scale=1.1)   # arm links 10 % heavy
    wrench = estimator.predict({"observation.state": s, "observation.base.pose": p})
"""

from __future__ import annotations

import mujoco
import numpy as np

from paint_data.datasets.schema import BASE_POSE_KEY, STATE_KEY
from paint_data.errors import ConfigError
from paint_data.sim import spot_constants as spot
from paint_data.sim.embodiment import ARM, check_history_length
from paint_data.sim.math3d import quat_mul, world_to_heading, yaw_of
from paint_data.task import CONTROL_DT_S

__all__ = ["AnalyticEstimator"]


def _quat_log_velocity(q_from: np.ndarray, q_to: np.ndarray, dt: float) -> np.ndarray:
    """(n, 3) body-frame angular velocity (rad/s) turning wxyz ``q_from`` into ``q_to`` in dt."""
    conj = q_from * np.array([1.0, -1.0, -1.0, -1.0])
    delta = np.empty_like(q_from)
    quat_mul(delta, conj, q_to)
    delta *= np.where(delta[:, :1] < 0, -1.0, 1.0)
    sin_half = np.linalg.norm(delta[:, 1:], axis=1)
    angle = 2.0 * np.arctan2(sin_half, delta[:, 0])
    axis = delta[:, 1:] / np.maximum(sin_half, 1e-12)[:, None]
    return axis * (angle / dt)[:, None]


class AnalyticEstimator:
    """Model-based intent estimate from arm proprioception, arm commands and the base pose.

    Shares the estimator interface (``fit`` / ``predict`` on windows), but learns nothing:
    ``fit`` only records the history length it was given.

    Args:
        history: H, frames per window (>= 1).
        link_mass_scale: factor on every arm link's mass and inertia in the model (1.0 is
            the simulator's exact model; 0.9 / 1.1 show what a 10 % model error costs).
        dt: time between frames (s), the 50 Hz control period by default.
    """

    input_keys = (STATE_KEY, BASE_POSE_KEY)
    kind = "analytic"

    def __init__(self, history: int = 8, link_mass_scale: float = 1.0,
                 dt: float = CONTROL_DT_S):
        check_history_length(history)
        if link_mass_scale <= 0:
            raise ConfigError(f"link_mass_scale must be > 0, got {link_mass_scale}")
        self.history, self.link_mass_scale, self.dt = history, link_mass_scale, dt
        self._model = None

    # ------------------------------------------------------------------ model
    def _build(self) -> None:
        from paint_data.sim.scene import build_scene

        model = build_scene().model
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        first_arm = model.body("r0/arm_link_sh0").id
        arm_bodies = [b for b in range(model.nbody)
                      if self._is_descendant(model, b, first_arm)]
        model.body_mass[arm_bodies] *= self.link_mass_scale
        model.body_inertia[arm_bodies] *= self.link_mass_scale
        joint = {name: model.joint(f"r0/{name}") for name in spot.ARM_JOINTS}
        self._arm_q = np.array([joint[n].qposadr[0] for n in spot.ARM_JOINTS])
        self._arm_qd = np.array([joint[n].dofadr[0] for n in spot.ARM_JOINTS])
        base = model.joint("r0/base")
        self._base_q, self._base_qd = base.qposadr[0], base.dofadr[0]
        actuators = {model.actuator_trnid[a, 0]: a for a in range(model.nu)}
        arm_act = np.array([actuators[joint[n].id] for n in spot.ARM_JOINTS])
        self._kp = model.actuator_gainprm[arm_act, 0].copy()
        self._kd = -model.actuator_biasprm[arm_act, 2].copy()
        self._force_limit = model.actuator_forcerange[arm_act].copy()
        self._grip_site = model.site("r0/grip").id
        self._model = model
        self._data = mujoco.MjData(model)
        self._init_qpos = model.qpos0.copy()

    @staticmethod
    def _is_descendant(model, body: int, ancestor: int) -> bool:
        while body > 0:
            if body == ancestor:
                return True
            body = model.body_parentid[body]
        return False

    # ------------------------------------------------------------------ interface
    def fit(self, windows: dict[str, np.ndarray], wrench: np.ndarray | None = None):
        """Nothing to learn; checks that the inputs are there and returns ``self``."""
        self._check_keys(windows)
        return self

    def predict(self, windows: dict[str, np.ndarray]) -> np.ndarray:
        """(n, 3) estimated Fx, Fy (N), tau_z (N·m), heading frame, for (n, H, D) windows."""
        state, base_pose = self._check(windows)
        if self._model is None:
            self._build()
        h = state.shape[1]
        if h == 1:
            return self._estimate(state[:, 0], state[:, 0], base_pose[:, 0], base_pose[:, 0],
                                  None, static=True)
        first = 2 if h >= 3 else 1  # pairs with a base velocity before them
        estimates = [self._estimate(state[:, k - 1], state[:, k], base_pose[:, k - 1],
                                    base_pose[:, k], base_pose[:, k - 2] if k >= 2 else None)
                     for k in range(first, h)]
        return np.mean(estimates, axis=0)

    def _check_keys(self, windows) -> None:
        missing = [k for k in self.input_keys if k not in windows]
        if missing:
            raise ConfigError(f"the analytic estimator needs feature {missing[0]!r}")

    def _check(self, windows) -> tuple[np.ndarray, np.ndarray]:
        self._check_keys(windows)
        state = np.asarray(windows[STATE_KEY], dtype=np.float64)
        pose = np.asarray(windows[BASE_POSE_KEY], dtype=np.float64)
        if state.ndim != 3 or state.shape[2] != ARM.frame_dim or pose.shape[:2] != state.shape[:2]:
            raise ConfigError(f"expected (n, H, {ARM.frame_dim}) state and (n, H, 7) base pose "
                              f"windows, got {state.shape} and {pose.shape}")
        return state, pose

    # ------------------------------------------------------------------ dynamics
    def _estimate(self, s0, s1, p0, p1, p_before, static: bool = False) -> np.ndarray:
        """Estimates from frame pairs (s0, s1) of (n, 18) state and (n, 7) base pose."""
        dt, n = self.dt, s0.shape[0]
        q = 0.5 * (s0[:, :6] + s1[:, :6])
        qd = 0.5 * (s0[:, 6:12] + s1[:, 6:12])
        qdd = np.zeros_like(qd) if static else (s1[:, 6:12] - s0[:, 6:12]) / dt
        command = s1[:, 12:18]  # the command applied between the two frames
        tau = np.clip(self._kp * (command - q) - self._kd * qd, *self._force_limit.T)

        quat = p0[:, 3:7] + p1[:, 3:7] * np.where(
            np.sum(p0[:, 3:7] * p1[:, 3:7], axis=1, keepdims=True) < 0, -1.0, 1.0)
        quat /= np.linalg.norm(quat, axis=1, keepdims=True)
        pos = 0.5 * (p0[:, :3] + p1[:, :3])
        if static:
            lin_vel = ang_vel = lin_acc = ang_acc = np.zeros((n, 3))
        else:
            lin_vel = (p1[:, :3] - p0[:, :3]) / dt
            ang_vel = _quat_log_velocity(p0[:, 3:7], p1[:, 3:7], dt)
            if p_before is None:
                lin_acc = ang_acc = np.zeros((n, 3))
            else:
                lin_acc = (lin_vel - (p0[:, :3] - p_before[:, :3]) / dt) / dt
                ang_acc = (ang_vel - _quat_log_velocity(p_before[:, 3:7], p0[:, 3:7], dt)) / dt

        m, d = self._model, self._data
        bq, bd = self._base_q, self._base_qd
        wrench_on_hand = np.empty((n, 6))  # r = Jᵀ w, w the external wrench on the hand
        jacp, jacr = np.empty((3, m.nv)), np.empty((3, m.nv))
        for i in range(n):  # MuJoCo's inverse dynamics is per state
            d.qpos[:] = self._init_qpos
            d.qpos[bq:bq + 3], d.qpos[bq + 3:bq + 7] = pos[i], quat[i]
            d.qpos[self._arm_q] = q[i]
            d.qvel[:] = 0.0
            d.qvel[bd:bd + 3], d.qvel[bd + 3:bd + 6] = lin_vel[i], ang_vel[i]
            d.qvel[self._arm_qd] = qd[i]
            d.qacc[:] = 0.0
            d.qacc[bd:bd + 3], d.qacc[bd + 3:bd + 6] = lin_acc[i], ang_acc[i]
            d.qacc[self._arm_qd] = qdd[i]
            mujoco.mj_inverse(m, d)
            residual = d.qfrc_inverse[self._arm_qd] - tau[i]
            mujoco.mj_jacSite(m, d, jacp, jacr, self._grip_site)
            jac = np.vstack([jacp[:, self._arm_qd], jacr[:, self._arm_qd]])  # (6, 6)
            wrench_on_hand[i] = np.linalg.lstsq(jac.T, residual, rcond=None)[0]
        yaw = yaw_of(p1[:, 3:7])
        force = world_to_heading(wrench_on_hand[:, :3], yaw)
        return np.stack([force[:, 0], force[:, 1], wrench_on_hand[:, 5]], axis=1)
