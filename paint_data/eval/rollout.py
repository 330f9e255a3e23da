"""Closed-loop rollouts: run a policy in the environment and record what metrics and plots need.

Every environment of the batch runs exactly one episode (no auto-reset); an episode's frames
after its termination are masked out by ``alive``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from paint_data.policies.base import Policy
from paint_data.sim.env import TERMINATION_REASONS, TransportEnv
from paint_data.sim.math3d import world_to_heading, yaw_of

__all__ = ["Trajectory", "rollout"]


@dataclass
class Trajectory:
    """Recorded episodes, arrays shaped (T, n, ...) over T control steps and n environments.

    Attributes:
        time_s: (T,) episode time at each step (s).
        alive: (T, n) the episode was running during the step.
        base_xy: (T, n, 2) base position, world (m).
        payload_xy: (T, n, 2) payload centre, world (m).
        partner_xy: (T, n, 2) partner handle, world (m).
        base_command: (T, n, 3) LL command vx, vy (m/s), wz (rad/s), heading frame.
        base_twist: (T, n, 3) achieved vx, vy (m/s), yaw rate (rad/s), heading frame.
        wrench: (T, n, 3) true intent Fx, Fy (N), tau_z (N·m), heading frame.
        ee_force: (T, n, 3) force the gripper exerts on the payload, world (N).
        ee_torque: (T, n, 3) torque about the grip site, world (N·m).
        ee_velocity: (T, n, 3) gripper-site velocity, heading frame (m/s).
        ee_offset: (T, n, 2) gripper-site position relative to the base, heading frame (m).
        payload_tilt_deg: (T, n) angle between the payload's z axis and the vertical (deg).
        reward: (T, n) total reward.
        reward_terms: {name: (T, n)} weighted reward terms.
        mass_kg: (n,) payload masses.
        reason: (n,) termination reason names.
        episode_steps: (n,) steps each episode ran.
        estimated_wrench: (T, n, 3) the policy's estimated intent, when it runs an estimator
            (a ``last_estimate`` attribute, see ``policies.estimated``), else None.
    """

    time_s: np.ndarray
    alive: np.ndarray
    base_xy: np.ndarray
    payload_xy: np.ndarray
    partner_xy: np.ndarray
    base_command: np.ndarray
    base_twist: np.ndarray
    wrench: np.ndarray
    ee_force: np.ndarray
    ee_torque: np.ndarray
    ee_velocity: np.ndarray
    ee_offset: np.ndarray
    payload_tilt_deg: np.ndarray
    reward: np.ndarray
    reward_terms: dict
    mass_kg: np.ndarray
    reason: list
    episode_steps: np.ndarray
    estimated_wrench: np.ndarray | None = None


def rollout(env: TransportEnv, policy: Policy, seed: int | None = None,
            progress=None) -> Trajectory:
    """Run one episode in each of ``env``'s environments with ``policy`` and record it.

    Args:
        env: an environment built with ``auto_reset=False``.
        policy: any :class:`Policy`.
        seed: reset seed (environment i's episode is seeded by (seed, i)).
        progress: optional callable ``progress(step, total)`` for progress bars.
    """
    if env.config.auto_reset:
        raise ValueError("rollout needs an environment with auto_reset=False")
    obs = env.reset(seed)
    policy.reset(np.arange(env.n))
    total = env.config.max_steps
    keys = ("base_xy", "payload_xy", "partner_xy", "base_command", "base_twist", "wrench",
            "ee_force", "ee_torque", "ee_velocity", "ee_offset", "payload_tilt_deg", "reward",
            "alive")
    rec = {k: [] for k in keys}
    terms = {}
    alive = np.ones(env.n, bool)
    reason = np.zeros(env.n, int)
    steps = np.zeros(env.n, int)
    estimates = [] if hasattr(policy, "last_estimate") else None
    for step in range(total):
        action = policy.act(obs)
        if estimates is not None:
            estimates.append(np.array(policy.last_estimate, dtype=np.float64))
        obs, reward, terminated, truncated, info = env.step(action)
        rec["alive"].append(alive.copy())
        qpos = env._qpos
        base_quat = qpos[:, env._base_q + 3:env._base_q + 7]
        rec["base_xy"].append(qpos[:, env._base_q:env._base_q + 2].copy())
        rec["payload_xy"].append(env._site_xpos[:, env._site["payload/com"], :2].copy())
        rec["partner_xy"].append(env._site_xpos[:, env._site["payload/partner"], :2].copy())
        rec["base_command"].append(info["base_command"].copy())
        rec["base_twist"].append(env._base_twist())
        rec["wrench"].append(info["wrench"].copy())
        grasp = env.grasp_wrench()
        rec["ee_force"].append(grasp[:, :3])
        rec["ee_torque"].append(grasp[:, 3:])
        grip_vel = env._sensordata[:, env._sensor["r0/grip_linvel"]]
        rec["ee_velocity"].append(world_to_heading(grip_vel, yaw_of(base_quat)))
        (grip_offset, _), _ = env._kinematics  # relative to the base, heading frame
        rec["ee_offset"].append(grip_offset[:, :2].copy())
        pq = qpos[:, env._payload_q + 3:env._payload_q + 7]
        up_z = np.clip(1.0 - 2.0 * (pq[:, 1] ** 2 + pq[:, 2] ** 2), -1.0, 1.0)
        rec["payload_tilt_deg"].append(np.degrees(np.arccos(up_z)))
        rec["reward"].append(reward)
        for name, value in info["reward_terms"].items():
            terms.setdefault(name, []).append(value)
        done = (terminated | truncated) & alive
        reason[done] = info["termination_reason"][done]
        steps[alive] += 1
        alive &= ~(terminated | truncated)
        if progress is not None:
            progress(step + 1, total)
        if not alive.any():
            break
    arrays = {k: np.asarray(v) for k, v in rec.items()}
    return Trajectory(
        time_s=np.arange(arrays["alive"].shape[0]) * env.dt, reward_terms={
            k: np.asarray(v) for k, v in terms.items()}, mass_kg=env.state.mass_kg.copy(),
        reason=[TERMINATION_REASONS[r] for r in reason], episode_steps=steps,
        estimated_wrench=None if estimates is None else np.asarray(estimates), **arrays)
