"""The environment's public, read-only view of its state: one :class:`TransportState` per step.

:class:`~paint_data.sim.env.TransportEnv` computes it once after every step and reset
(``env.snapshot``); the recorder, the evaluation, the benchmarks and the envelope read only
this. Per-robot arrays are shaped ``(n_envs, n_robots, ...)``, per-scene
arrays ``(n_envs, ...)``. Frames: "world" is MuJoCo's; "heading" is the robot's yaw-only
frame (x forward, z up); quaternions are wxyz.

MuJoCo's derived quantities (site poses, sensors, contact and constraint forces) describe the
state at the start of the last physics substep, i.e. they lag ``qpos``/``qvel`` by 10 ms.

Arrays are views marked read-only: copy one before changing it.

:class:`EnvState` is the other half: the per-episode bookkeeping the env carries from step to
step (seeded generators, plans, noise draws, histories), private to ``sim/``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from paint_data.lowpass import WrenchFilter
from paint_data.sim.leaders import LeaderPlan
from paint_data.sim.profiles import WrenchPlan

__all__ = ["TransportState", "EnvState", "rotation_to_quat"]


@dataclass(frozen=True)
class TransportState:
    """The state after the last step (or reset), batched over environments and robots.

    Episode:
        episode_step: (n,) control steps taken in the current episode.
        time_s: (n,) episode time (s).
        episode_seed: (n,) seed of the current episode.
        mass_kg: (n,) simulated payload mass (kg).
        intent: (n, 3) the leader's true intent Fx, Fy (N), tau_z (N·m) that the *next* step
            applies, leader frame (robot 0's heading less its mount yaw), expressed at the
            centroid of the grasp points (for one robot: its heading and grasp, what its
            observation shows).
        leader_wrench_world: (n, 3) the same intent's planar force in the world frame (N) and
            tau_z (N·m).
        leader_reference: (n, 3) an emergent leader's hidden reference for its hand: x, y
            (m, world) and the payload heading it steers to (rad); zeros for ``scripted``.

    Robots (n, R, ...):
        base_pos: base position, world (m).
        base_quat: base orientation, world.
        base_yaw: heading (rad).
        base_twist: vx, vy (m/s, heading frame) and yaw rate (rad/s).
        grip_pos: grip-site position, world (m).
        grip_quat: grip-site orientation, world.
        grip_vel: grip-site linear velocity, world (m/s).
        grip_offset: grip site relative to the base, heading frame (m).
        grip_rel_vel: grip-site velocity relative to the base, heading frame (m/s).
        grip_yaw: grip-site yaw relative to the base heading (rad).
        grasp_wrench: force (N) and torque about the grip site (N·m) the gripper exerts on the
            payload, world frame (from the grasp weld).
        wrench: the noise-free privileged wrench the robot's ``wrench`` observation shows,
            Fx, Fy (N, its heading frame), tau_z (N·m): the intent for one robot; in a team
            the wrench it receives through its grasp (payload on gripper, yaw moment about
            the grip).
        hl_frame: the newest noise-free o_trans frame (the embodiment's channels).
        joint_pos: the 19 actuated joint positions (legs, arm, gripper; MuJoCo order; rad),
            what the LL reads.
        joint_vel: their velocities (rad/s).
        payload_offset: payload centre relative to the base, heading frame (m).
        payload_rel_vel: payload-centre velocity relative to the base, heading frame (m/s).
        payload_height_in_base: payload centre above the base origin along the base z (m).

    Payload and partner (n, ...):
        payload_pos: payload centre, world (m).
        payload_quat: payload orientation, world.
        payload_vel: payload-centre linear velocity, world (m/s).
        payload_tilt_deg: angle between the payload's z axis and the vertical (deg).
        handle_pos: the partner's handle, world (m).
        partner_wrench: force (N) and torque (N·m) the partner applied during the last step, at
            the payload's centre of mass, world frame (MuJoCo ``xfrc_applied``).

    Simulator state (n, ...), what exact replay restores (:mod:`paint_data.sim.replay`):
        qpos, qvel: MuJoCo's generalized positions and velocities now.
        substep_qpos, substep_qvel, substep_qacc_warmstart, substep_ctrl,
        substep_payload_xfrc, substep_time: the state at the start of the last physics
            substep, with its controls, the partner's payload ``xfrc_applied`` row and the
            solver warm start: ``mj_forward`` on it reproduces every derived quantity above.
    """

    episode_step: np.ndarray
    time_s: np.ndarray
    episode_seed: np.ndarray
    mass_kg: np.ndarray
    intent: np.ndarray
    leader_wrench_world: np.ndarray
    leader_reference: np.ndarray
    base_pos: np.ndarray
    base_quat: np.ndarray
    base_yaw: np.ndarray
    base_twist: np.ndarray
    grip_pos: np.ndarray
    grip_quat: np.ndarray
    grip_vel: np.ndarray
    grip_offset: np.ndarray
    grip_rel_vel: np.ndarray
    grip_yaw: np.ndarray
    grasp_wrench: np.ndarray
    wrench: np.ndarray
    hl_frame: np.ndarray
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    payload_offset: np.ndarray
    payload_rel_vel: np.ndarray
    payload_height_in_base: np.ndarray
    payload_pos: np.ndarray
    payload_quat: np.ndarray
    payload_vel: np.ndarray
    payload_tilt_deg: np.ndarray
    handle_pos: np.ndarray
    partner_wrench: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    substep_qpos: np.ndarray
    substep_qvel: np.ndarray
    substep_qacc_warmstart: np.ndarray
    substep_ctrl: np.ndarray
    substep_payload_xfrc: np.ndarray
    substep_time: np.ndarray

    def __post_init__(self) -> None:
        for f in fields(self):
            getattr(self, f.name).flags.writeable = False

    @property
    def n_envs(self) -> int:
        return self.base_pos.shape[0]

    @property
    def n_robots(self) -> int:
        return self.base_pos.shape[1]


def rotation_to_quat(rot: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotation matrices to (n, 4) unit quaternions wxyz, w >= 0.

    Evaluates the four standard formulas and keeps, per row, the one whose pivot (the
    largest of 1 + trace and the diagonal terms) keeps it well conditioned.
    """
    r = rot
    t0 = 1.0 + r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    t1 = 1.0 + r[:, 0, 0] - r[:, 1, 1] - r[:, 2, 2]
    t2 = 1.0 - r[:, 0, 0] + r[:, 1, 1] - r[:, 2, 2]
    t3 = 1.0 - r[:, 0, 0] - r[:, 1, 1] + r[:, 2, 2]
    pivots = np.stack([t0, t1, t2, t3], axis=1)
    best = np.argmax(pivots, axis=1)
    s = 0.5 / np.sqrt(np.maximum(pivots[np.arange(len(r)), best], 1e-12))
    d21, d02, d10 = r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]
    s21, s02, s10 = r[:, 2, 1] + r[:, 1, 2], r[:, 0, 2] + r[:, 2, 0], r[:, 1, 0] + r[:, 0, 1]
    candidates = np.stack([
        np.stack([t0, d21, d02, d10], axis=1),
        np.stack([d21, t1, s10, s02], axis=1),
        np.stack([d02, s10, t2, s21], axis=1),
        np.stack([d10, s02, s21, t3], axis=1)], axis=1)  # (n, 4 branches, 4)
    quat = candidates[np.arange(len(r)), best] * s[:, None]
    quat *= np.where(quat[:, :1] < 0, -1.0, 1.0)
    return quat / np.linalg.norm(quat, axis=1, keepdims=True)


@dataclass
class EnvState:
    """Episode state carried between steps: (n, ...) per environment, (rows, ...) per robot."""

    rngs: list[np.random.Generator]
    step: np.ndarray  # (n,) control steps taken in the episode
    episode_seed: np.ndarray  # (n,) seed of the current episode
    mass_kg: np.ndarray  # (n,) simulated payload mass
    plan: WrenchPlan
    noise: np.ndarray  # (n, max_steps + 1, R, frame_dim + 3) standard-normal draws
    history: np.ndarray  # (rows, H, frame_dim) noise-free proprioceptive frames
    noisy_history: np.ndarray  # (rows, H, frame_dim) the same with observation noise
    action: np.ndarray  # (rows, action_dim) last normalised HL action
    joint_command: np.ndarray  # (rows, 18) last leg (the LL's) and arm joint targets (rad)
    prev_vel: np.ndarray  # (rows, 2, 3) last EE and payload velocities, heading frame
    acc: np.ndarray  # (rows, 2, 3) EE and payload accelerations over the last step
    prev_qvel: np.ndarray  # (rows, 6) arm joint velocities, for joint accelerations
    target_z: np.ndarray  # (n,) partner handle target height above ground (m)
    wrench_filter: WrenchFilter  # the low-pass of the policy's wrench, one per robot row
    leader: LeaderPlan | None = None  # emergent leaders: parameters and hidden reference
    leader_noise: np.ndarray | None = None  # (n, max_steps + 1, 3) tremor draws
    leader_start: np.ndarray | None = None  # (n, 3) handle x, y (m) and payload yaw at start
    leader_seen: np.ndarray | None = None  # (n, B, 6) what the leader perceived, newest last
    leader_intent: np.ndarray | None = None  # (n, 3) intent the next step applies
    leader_reference: np.ndarray | None = None  # (n, 3) reference x, y (m), heading (rad)
