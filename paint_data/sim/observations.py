"""What a :class:`~paint_data.sim.env.TransportEnv` shows: the o_trans frames with their
noise, the observation groups (``policy``, ``wrench``, ``critic``, and with the oscillation
latch ``wrench_latched``) and the public snapshot.

The observation / action layout is the embodiment's contract (:mod:`paint_data.sim.embodiment`);
for the ``arm`` embodiment:

Action (rows, 9), normalised to [-1, 1] and clipped there:
    [0:3] base command = a * the LL envelope's per-axis maxima (m/s, m/s, rad/s), heading
          frame, then clipped into the envelope (:class:`CommandEnvelope`);
    [3:9] arm joint targets = default arm pose + a * ``arm_scale_rad``, clipped to joint ranges.

Observation groups (dict of float32 arrays):
    ``policy`` (rows, H*18): o_trans, H frames oldest first, each [arm q (6, rad), arm qd
               (6, rad/s), previous arm joint command (6, rad)], with proprioceptive noise.
    ``wrench`` (rows, 3): privileged wrench Fx, Fy (N), tau_z (N·m), heading frame (the
               intent, or in a team the received wrench: :mod:`paint_data.sim.env`), with noise.
    ``critic`` (rows, H*18 + 27): noise-free o_trans, true wrench, base twist (vx, vy, wz),
               EE position, velocity, acceleration, payload position, velocity,
               acceleration (relative to the base, heading frame; m, m/s, m/s^2), EE yaw
               relative to the base (rad), payload mass (kg), payload height in the base
               frame (m); with ``EnvConfig.critic_payload_tilt`` then the payload's tilt
               from level (rad), one more column.
    ``wrench_latched`` (rows, 1), only with ``EnvConfig.oscillation_lowpass_s``: 1 once the
               row's oscillation latch has tripped in its episode, else 0
               (:class:`paint_data.lowpass.WrenchFilter`).
"""

from __future__ import annotations

import numpy as np

from paint_data.sim.intent import next_intent, observed_wrench, privileged_wrench
from paint_data.sim.kinematics import base_pose_rows, grasp_wrench, grip_yaw, leader_yaw
from paint_data.sim.math3d import tilt_of, yaw_of
from paint_data.sim.partner import heading_to_world
from paint_data.sim.state import TransportState, rotation_to_quat

__all__ = ["proprio_frame", "observation_groups", "build_snapshot", "critic_slices",
           "push_frame"]


def proprio_frame(env, ids=None) -> tuple[np.ndarray, np.ndarray]:
    """The current o_trans frame of every robot row of environments ``ids`` (all when
    None), (k * R, frame_dim), noise-free and noisy: the embodiment's joint positions,
    velocities and previous commands (arm targets, or for ``legs`` the LL's leg targets)."""
    st, nc = env.state, env.config.noise
    envs = np.arange(env.n) if ids is None else np.asarray(ids, dtype=int)
    step = np.minimum(st.step[envs], env.config.max_steps)
    # each embodiment group's frames into its robots' rows (a mixed team's padded)
    frame = np.zeros((envs.size, env.robots, env.frame_dim))
    noisy = np.zeros_like(frame)
    for body, members, frame_q, frame_qd, frame_command in env._groups:
        q = env._qpos[envs][:, frame_q]  # (k, R_g, joints)
        qd = env._qvel[envs][:, frame_qd]
        command = st.joint_command[env.robot_rows(envs)].reshape(
            envs.size, env.robots, -1)[:, members][..., frame_command]
        eps = st.noise[envs, step][:, members]  # (k, R_g, frame_dim + 3)
        joints = q.shape[-1]
        own = np.concatenate([q, qd, command], axis=-1)
        frame[:, members, :body.frame_dim] = own  # a copy: the noise below is the noisy's
        own[..., :joints] += nc.arm_q_std_rad * eps[..., :joints]
        own[..., joints:2 * joints] += nc.arm_qd_std_rad_s * eps[..., joints:2 * joints]
        noisy[:, members, :body.frame_dim] = own
    return (frame.reshape(-1, env.frame_dim), noisy.reshape(-1, env.frame_dim))


def observation_groups(env) -> dict[str, np.ndarray]:
    """Observation groups for the current state (see the module docstring)."""
    st, nc = env.state, env.config.noise
    rows = env.rows
    step = np.minimum(st.step, env.config.max_steps)
    true_wrench = observed_wrench(env)
    frame_dim = env.frame_dim
    eps = st.noise[np.arange(env.n), step, :, frame_dim:frame_dim + 3].reshape(rows, 3)
    shown = st.wrench_filter.shown if env.config.filters_wrench else true_wrench
    noisy_wrench = shown + eps * np.array([nc.force_std_n, nc.force_std_n, nc.torque_std_nm])
    (ee_pos, ee_vel), (pl_pos, pl_vel) = env._kinematics
    ee_acc, pl_acc = st.acc[:, 0], st.acc[:, 1]
    _, base_quat = base_pose_rows(env)
    ee_yaw = grip_yaw(env, yaw_of(base_quat))
    critic = np.concatenate([
        st.history.reshape(rows, -1), true_wrench, env._twist, ee_pos, ee_vel, ee_acc,
        pl_pos, pl_vel, pl_acc, ee_yaw[:, None],
        np.repeat(st.mass_kg, env.robots)[:, None], env._payload_height[:, None],
        *([np.repeat(env._payload_tilt, env.robots)[:, None]]
          if env.config.critic_payload_tilt else [])], axis=1)
    obs = {"policy": st.noisy_history.reshape(rows, -1), "wrench": noisy_wrench,
           "critic": critic}
    if env.config.oscillation_lowpass_s:
        obs["wrench_latched"] = st.wrench_filter.latched[:, None]
    return {k: np.nan_to_num(v).astype(np.float32) for k, v in obs.items()}


def build_snapshot(env) -> TransportState:
    st, rows = env.state, env.rows
    qpos, qvel = env._qpos, env._qvel
    base_pos, base_quat = (a.copy() for a in base_pose_rows(env))
    yaw = yaw_of(base_quat)
    grip_rot = env._site_xmat[:, env._grip_site].reshape(rows, 3, 3)
    payload_quat = qpos[:, env._payload_q + 3:env._payload_q + 7].copy()
    (ee_pos, ee_vel), (pl_pos, pl_vel) = env._kinematics
    team = lambda a: np.ascontiguousarray(env.per_robot(a))  # noqa: E731 - rows -> (n, R)
    intent = next_intent(env)
    leader_world = np.concatenate([heading_to_world(intent[:, :2], leader_yaw(env)),
                                   intent[:, 2:]], axis=1)
    return TransportState(
        episode_step=st.step.copy(), time_s=st.step * env.dt,
        episode_seed=st.episode_seed.copy(), mass_kg=st.mass_kg.copy(),
        intent=intent, leader_wrench_world=leader_world,
        leader_reference=(st.leader_reference.copy() if st.leader_reference is not None
                          else np.zeros((env.n, 3))),
        base_pos=team(base_pos), base_quat=team(base_quat), base_yaw=team(yaw),
        base_twist=team(env._twist.copy()),
        grip_pos=env._site_xpos[:, env._grip_site].copy(),
        grip_quat=team(rotation_to_quat(grip_rot)),
        grip_vel=env._sensordata[:, env._grip_sensor].copy(),
        grip_offset=team(ee_pos.copy()), grip_rel_vel=team(ee_vel.copy()),
        grip_yaw=team(grip_yaw(env, yaw)),
        grasp_wrench=np.ascontiguousarray(grasp_wrench(env)),
        wrench=team(privileged_wrench(env, intent)),
        hl_frame=team(st.history[:, -1].copy()),
        joint_pos=qpos[:, env._joint_q].copy(), joint_vel=qvel[:, env._joint_qd].copy(),
        payload_offset=team(pl_pos.copy()), payload_rel_vel=team(pl_vel.copy()),
        payload_height_in_base=team(env._payload_height.copy()),
        payload_pos=env._site_xpos[:, env._site["payload/com"]].copy(),
        payload_quat=payload_quat,
        payload_vel=env._sensordata[:, env._sensor["payload/linvel"]].copy(),
        payload_tilt_deg=np.degrees(tilt_of(payload_quat)),
        handle_pos=env._site_xpos[:, env._site["payload/partner"]].copy(),
        partner_wrench=env._xfrc[:, env._payload_body].copy(),
        qpos=qpos.copy(), qvel=qvel.copy(),
        **{f"substep_{name}": value.copy() for name, value in env._substep.items()})


def critic_slices(o_trans_width: int, payload_tilt: bool = False) -> dict[str, slice]:
    """Named column ranges of a ``critic`` observation whose o_trans is this wide
    (``payload_tilt``: with ``EnvConfig.critic_payload_tilt``'s last column)."""
    names = [("o_trans", o_trans_width), ("wrench", 3), ("base_twist", 3), ("ee_pos", 3),
             ("ee_vel", 3), ("ee_acc", 3), ("payload_pos", 3), ("payload_vel", 3),
             ("payload_acc", 3), ("ee_yaw", 1), ("payload_mass", 1), ("payload_height", 1),
             *([("payload_tilt", 1)] if payload_tilt else [])]
    out, start = {}, 0
    for name, width in names:
        out[name] = slice(start, start + width)
        start += width
    return out


def push_frame(history: np.ndarray, frame: np.ndarray) -> None:
    history[:, :-1] = history[:, 1:]
    history[:, -1] = frame
