"""Derived kinematics of a :class:`~paint_data.sim.env.TransportEnv`'s current state, per
robot row: base pose and twist, EE and payload motion relative to the base, grasp wrenches.

Functions of the env (read inside ``sim/`` only); quantities in the heading frame are the base
frame turned by its yaw only. They describe the start of the last physics substep (MuJoCo's
derived quantities lag ``qpos`` by 10 ms; see the env's docstring).
"""

from __future__ import annotations

import numpy as np

from paint_data.sim.math3d import cross, quat_rotate_inverse, world_to_heading, wrap_angle, yaw_of

__all__ = ["base_pose_rows", "leader_yaw", "relative_kinematics", "base_twist",
           "payload_height", "grasp_wrench", "received_wrench", "received_from_grasp", "grip_yaw",
           "world_yaw_rate"]


def base_pose_rows(env) -> tuple[np.ndarray, np.ndarray]:
    """(rows, 3) base positions and (rows, 4) orientations."""
    qpos = env._qpos
    return (qpos[:, env._base_pos_q].reshape(env.rows, 3),
            qpos[:, env._base_quat_q].reshape(env.rows, 4))


def leader_yaw(env) -> np.ndarray:
    """(n,) heading of the leader frame (rad): robot 0's heading less its mount yaw."""
    return yaw_of(env._qpos[:, env._base_quat_q[0]]) - env._leader_yaw_offset


def relative_kinematics(env):
    """EE and payload (position, velocity) relative to the base, heading frame, (rows, 3)
    each."""
    rows = env.rows
    base_pos, base_quat = base_pose_rows(env)
    yaw = yaw_of(base_quat)
    base_vel = env._qvel[:, env._base_lin_qd].reshape(rows, 3)
    sites, sensors = env._site_xpos, env._sensordata
    payload_pos = np.repeat(sites[:, env._site["payload/com"]], env.robots, axis=0)
    payload_vel = np.repeat(sensors[:, env._sensor["payload/linvel"]], env.robots, axis=0)
    ee_pos = world_to_heading(sites[:, env._grip_site].reshape(rows, 3) - base_pos, yaw)
    pl_pos = world_to_heading(payload_pos - base_pos, yaw)
    ee_vel = world_to_heading(sensors[:, env._grip_sensor].reshape(rows, 3) - base_vel, yaw)
    pl_vel = world_to_heading(payload_vel - base_vel, yaw)
    return (ee_pos, ee_vel), (pl_pos, pl_vel)


def base_twist(env) -> np.ndarray:
    rows = env.rows
    _, quat = base_pose_rows(env)
    vel = world_to_heading(env._qvel[:, env._base_lin_qd].reshape(rows, 3), yaw_of(quat))
    yaw_rate = world_yaw_rate(env._xmat[:, env._base_body].reshape(rows, 3, 3),
                               env._qvel[:, env._base_ang_qd].reshape(rows, 3))
    return np.concatenate([vel[:, :2], yaw_rate[:, None]], axis=1)


def payload_height(env) -> np.ndarray:
    base_pos, quat = base_pose_rows(env)
    payload = np.repeat(env._site_xpos[:, env._site["payload/com"]], env.robots, axis=0)
    return quat_rotate_inverse(quat, payload - base_pos)[:, 2]


def grasp_wrench(env) -> np.ndarray:
    """(n, R, 6) force (N) and torque about the grip site (N·m) each gripper exerts on the
    payload, world frame (from the weld constraint, via ``cfrc_ext``)."""
    cfrc = env._cfrc_ext[:, env._gripper_body]  # on the gripper: [torque, force] at com
    force_on_gripper = cfrc[..., 3:]
    point = env._site_xpos[:, env._grip_site]
    com = env._subtree_com[:, env._root_body]
    torque_on_gripper = cfrc[..., :3] + cross(com - point, force_on_gripper)
    return -np.concatenate([force_on_gripper, torque_on_gripper], axis=-1)


def received_wrench(env) -> np.ndarray:
    """(rows, 3) the planar wrench each robot receives through its grasp: the payload's
    force on the gripper Fx, Fy (N, the robot's heading frame) and yaw moment about the
    grip (N·m)."""
    _, quat = base_pose_rows(env)
    return received_from_grasp(grasp_wrench(env).reshape(env.rows, 6), yaw_of(quat))


def received_from_grasp(grasp: np.ndarray, base_yaw: np.ndarray) -> np.ndarray:
    """(n, 3) the received wrench (:func:`received_wrench`) from (n, 6) grasp wrenches (the
    gripper's force (N) and torque about the grip (N·m) on the payload, world frame: a
    dataset's ``observation.ee.wrench``) and (n,) base headings (rad)."""
    on_gripper = -np.asarray(grasp, dtype=np.float64)
    force = world_to_heading(on_gripper[:, :3], base_yaw)
    return np.concatenate([force[:, :2], on_gripper[:, 5:6]], axis=1)


def grip_yaw(env, base_yaw: np.ndarray) -> np.ndarray:
    """(rows,) grip-site yaw relative to the base heading (rad)."""
    grip_rot = env._site_xmat[:, env._grip_site].reshape(env.rows, 3, 3)
    return wrap_angle(np.arctan2(grip_rot[:, 1, 0], grip_rot[:, 0, 0]) - base_yaw)


def world_yaw_rate(rot: np.ndarray, omega_body: np.ndarray) -> np.ndarray:
    """(k,) yaw rate (rad/s) of bodies with (k, 3, 3) orientations and (k, 3) body-frame
    angular velocities: the world z component of R @ omega."""
    # Contiguous operands: einsum's summation order (its last bits) depends on the layout.
    return np.einsum("nj,nj->n", np.ascontiguousarray(rot[:, 2, :]),
                     np.ascontiguousarray(omega_body))
