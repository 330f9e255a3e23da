"""Closed-loop rollouts as :class:`Trajectory` arrays, from the one recorder's frames.

A trajectory is built from dataset frames (:func:`trajectory_from_frames`): the rollout of an
evaluation records them with :func:`paint_data.collect.recorder.record_episodes`, exactly as
``collect`` does, and :func:`trajectory_from_dataset` reads the same frames back from any
collected dataset. Step t pairs what drove it (frame t: the intent, the command, the reward,
the estimate) with the state it produced (frame t + 1: twist, grasp wrench, poses). A rollout
also has each episode's terminal frame (the state after its last step); a dataset does not,
so recomputed from a dataset an episode's last step is left out.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from paint_data.collect.recorder import OBSERVATION_KEYS, record_episodes
from paint_data.collect.video import QPOS_KEY
from paint_data.datasets.loader import episode_frames
from paint_data.datasets.schema import (
    ACTION_KEY,
    BASE_POSE_KEY,
    BASE_TWIST_KEY,
    EE_POSE_KEY,
    EE_VELOCITY_KEY,
    EE_WRENCH_KEY,
    ESTIMATE_KEY,
    MASS_KEY,
    PARTNER_HANDLE_KEY,
    PAYLOAD_POSE_KEY,
    REWARD_KEY,
    REWARD_TERMS_KEY,
    STATE_KEY,
    WRENCH_KEY,
)
from paint_data.datasets.schema import features as dataset_features
from paint_data.policies.base import Policy
from paint_data.sim.env import TERMINATION_REASONS, TransportEnv
from paint_data.sim.math3d import world_to_heading, yaw_of
from paint_data.sim.rewards import REWARD_TERMS
from paint_data.task import CONTROL_DT_S

__all__ = ["Trajectory", "rollout", "trajectory_from_frames", "trajectory_from_dataset",
           "TRAJECTORY_FEATURES"]

# The dataset features a trajectory is built from.
TRAJECTORY_FEATURES = (WRENCH_KEY, BASE_TWIST_KEY, BASE_POSE_KEY, EE_POSE_KEY,
                       EE_VELOCITY_KEY, EE_WRENCH_KEY, PAYLOAD_POSE_KEY, PARTNER_HANDLE_KEY,
                       ACTION_KEY, REWARD_KEY, REWARD_TERMS_KEY)


@dataclass
class Trajectory:
    """Recorded episodes, arrays shaped (T, n, ...) over T control steps and n episodes.

    Attributes:
        time_s: (T,) episode time at each step (s).
        alive: (T, n) the episode was running during the step (and its result is known).
        base_xy: (T, n, 2) base position after the step, world (m).
        payload_xy: (T, n, 2) payload centre after the step, world (m).
        partner_xy: (T, n, 2) partner handle after the step, world (m).
        base_command: (T, n, 3) LL command vx, vy (m/s), wz (rad/s), heading frame.
        base_twist: (T, n, 3) achieved vx, vy (m/s), yaw rate (rad/s), heading frame.
        wrench: (T, n, 3) true intent applied during the step: Fx, Fy (N), tau_z (N·m),
            heading frame.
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
        estimated_wrench: (T, n, 3) the policy's estimated intent, when it ran an estimator,
            else None.
        frames: per episode, the recorded dataset frames (with ``sim.qpos``, for rendering)
            when the rollout kept them, else None.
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
    frames: list[dict[str, np.ndarray]] | None = None


def _stack(columns: list[np.ndarray], steps: int) -> np.ndarray:
    """(T, n, ...) from n per-episode (T_i, ...) arrays, zero past each episode's end."""
    out = np.zeros((steps, len(columns)) + columns[0].shape[1:])
    for i, column in enumerate(columns):
        out[:len(column), i] = column
    return out


def trajectory_from_frames(episodes: list[dict[str, np.ndarray]],
                           terminal: list[dict[str, np.ndarray]] | None = None,
                           reasons: list[str] | None = None,
                           dt: float = CONTROL_DT_S) -> Trajectory:
    """A :class:`Trajectory` from per-episode dataset frames.

    Args:
        episodes: per episode, feature -> (T_i, D) frames (``TRAJECTORY_FEATURES``, and
            ``observation.estimated.wrench`` when an estimator ran; payload mass optional).
        terminal: per episode, the observation frame after its last step; None (frames read
            from a dataset) leaves each episode's last step out.
        reasons: per episode, its termination reason name (None: unknown).
        dt: step period (s).
    """
    if not episodes:
        raise ValueError("no episodes to build a trajectory from")
    responses, lengths = [], []
    for k, frames in enumerate(episodes):
        after = {key: np.asarray(frames[key])[1:] for key in OBSERVATION_KEYS if key in frames}
        if terminal is not None:
            after = {key: np.concatenate([value, np.reshape(terminal[k][key],
                                                            (1,) + value.shape[1:])])
                     for key, value in after.items()}
        responses.append(after)
        lengths.append(len(after[BASE_TWIST_KEY]))
    steps = max(max(lengths), 1)
    lengths = np.array(lengths)

    def drive(key):
        return _stack([np.asarray(f[key], dtype=np.float64)[:n] for f, n in
                       zip(episodes, lengths)], steps)

    def response(key):
        return _stack([np.asarray(r[key], dtype=np.float64) for r in responses], steps)

    base_pose, ee_pose = response(BASE_POSE_KEY), response(EE_POSE_KEY)
    flat = lambda a: a.reshape(-1, a.shape[-1])  # noqa: E731 - (T, n, D) -> (T*n, D)
    yaw = yaw_of(flat(base_pose[..., 3:7]))
    grip_offset = world_to_heading(flat(ee_pose[..., :3] - base_pose[..., :3]), yaw)
    ee_velocity = world_to_heading(flat(response(EE_VELOCITY_KEY)), yaw)
    payload_pose = response(PAYLOAD_POSE_KEY)
    pq = payload_pose[..., 3:7]
    up_z = np.clip(1.0 - 2.0 * (pq[..., 1] ** 2 + pq[..., 2] ** 2), -1.0, 1.0)
    grasp = response(EE_WRENCH_KEY)
    terms = drive(REWARD_TERMS_KEY)
    mass = np.array([float(np.asarray(f[MASS_KEY]).reshape(-1)[0]) if MASS_KEY in f else np.nan
                     for f in episodes])
    estimate = drive(ESTIMATE_KEY) if all(ESTIMATE_KEY in f for f in episodes) else None
    return Trajectory(
        time_s=np.arange(steps) * dt, alive=np.arange(steps)[:, None] < lengths[None, :],
        base_xy=base_pose[..., :2], payload_xy=payload_pose[..., :2],
        partner_xy=response(PARTNER_HANDLE_KEY)[..., :2],
        base_command=drive(ACTION_KEY)[..., :3], base_twist=response(BASE_TWIST_KEY),
        wrench=drive(WRENCH_KEY), ee_force=grasp[..., :3], ee_torque=grasp[..., 3:],
        ee_velocity=ee_velocity.reshape(steps, -1, 3),
        ee_offset=grip_offset.reshape(steps, -1, 3)[..., :2],
        payload_tilt_deg=np.degrees(np.arccos(up_z)), reward=drive(REWARD_KEY),
        reward_terms={name: terms[..., j] for j, name in enumerate(REWARD_TERMS)},
        mass_kg=mass, reason=list(reasons) if reasons is not None else ["unknown"] * len(
            episodes), episode_steps=lengths, estimated_wrench=estimate)


def trajectory_from_dataset(root: str | Path, episodes=None) -> Trajectory:
    """The :class:`Trajectory` of a collected dataset's episodes (all, or the indices given),
    for metrics recomputed from what was recorded (each episode's last step is left out)."""
    frames, meta = episode_frames(root, [*TRAJECTORY_FEATURES, MASS_KEY],
                                  optional=[ESTIMATE_KEY], episodes=episodes)
    return trajectory_from_frames(frames, reasons=[m.get("paint/termination", "unknown")
                                                   for m in meta])


def rollout(env: TransportEnv, policy: Policy, seed: int | None = None,
            progress=None, keep_frames: bool = False) -> Trajectory:
    """Run one episode in each of ``env``'s environments with ``policy`` and record it.

    Args:
        env: an environment built with ``auto_reset=False``.
        policy: any :class:`Policy`.
        seed: reset seed (environment i's episode is seeded by (seed, i)).
        progress: optional callable ``progress(step, total)`` for progress bars.
        keep_frames: keep the recorded frames, with the simulator state, in ``frames``.
    """
    specs = dataset_features(estimator=hasattr(policy, "last_estimate"))
    dims = {k: specs[k]["shape"][0] for k in
            [*TRAJECTORY_FEATURES, MASS_KEY, ESTIMATE_KEY, STATE_KEY] if k in specs}
    if keep_frames:
        dims[QPOS_KEY] = env.model.nq
    batch = record_episodes(env, policy, dims, env.config.seed if seed is None else seed,
                            default_dtype=np.float64, progress=progress)
    traj = trajectory_from_frames(batch.episodes, batch.terminal,
                                  [TERMINATION_REASONS[r] for r in batch.reasons], env.dt)
    traj.mass_kg = batch.mass_kg
    if keep_frames:
        traj.frames = batch.episodes
    return traj
