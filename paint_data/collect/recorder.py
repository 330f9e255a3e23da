"""Frame buffers for a batch of environments: record every step in one vectorised write."""

from __future__ import annotations

import numpy as np

from paint_data.sim.env import TransportEnv

__all__ = ["EpisodeRecorder", "frame_before_step", "frame_after_step"]


def _rotation_to_quat(rot: np.ndarray) -> np.ndarray:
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


def frame_before_step(env: TransportEnv, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The observation part of a frame, (n, D) per feature, from the pre-step state."""
    critic = env.critic_slices()
    qpos = env._qpos
    base_pose = qpos[:, env._base_q:env._base_q + 7]
    grip = env._site["r0/grip"]
    ee_quat = _rotation_to_quat(env._site_xmat[:, grip].reshape(-1, 3, 3))
    payload_pose = np.concatenate([env._site_xpos[:, env._site["payload/com"]],
                                   qpos[:, env._payload_q + 3:env._payload_q + 7]], axis=1)
    return {
        "observation.state": obs["policy"][:, -18:],
        "observation.privileged.wrench": obs["critic"][:, critic["wrench"]],
        "observation.privileged.payload_mass": obs["critic"][:, critic["payload_mass"]],
        "observation.base.twist": obs["critic"][:, critic["base_twist"]],
        "observation.base.pose": base_pose,
        "observation.ee.pose": np.concatenate([env._site_xpos[:, grip], ee_quat], axis=1),
        "observation.ee.wrench": env.grasp_wrench(),
        "observation.payload.pose": payload_pose,
    }


def frame_after_step(action: np.ndarray, reward: np.ndarray, done: np.ndarray,
                     info: dict) -> dict[str, np.ndarray]:
    """The action and outcome part of a frame, (n, D) per feature."""
    return {
        "action": np.concatenate([info["base_command"], info["arm_command"]], axis=1),
        "action.normalized": np.clip(action, -1.0, 1.0),
        "next.reward": reward[:, None],
        "next.reward_terms": np.stack(list(info["reward_terms"].values()), axis=1),
        "next.done": done[:, None],
    }


class EpisodeRecorder:
    """Per-slot buffers of shape (n, max_steps, D); ``record`` writes all active slots at once.

    Args:
        n: environment slots.
        max_steps: longest episode (frames).
        dims: feature name -> width D.
        dtypes: feature name -> numpy dtype (float32 unless given).
    """

    def __init__(self, n: int, max_steps: int, dims: dict[str, int],
                 dtypes: dict[str, str] | None = None):
        dtypes = dtypes or {}
        self.buffers = {name: np.zeros((n, max_steps, dim), dtypes.get(name, np.float32))
                        for name, dim in dims.items()}
        self.length = np.zeros(n, dtype=np.int64)

    def record(self, frame: dict[str, np.ndarray], active: np.ndarray) -> None:
        rows = np.flatnonzero(active)
        steps = self.length[rows]
        for name, buffer in self.buffers.items():
            buffer[rows, steps] = frame[name][rows]
        self.length[rows] += 1

    def pop(self, slot: int) -> dict[str, np.ndarray]:
        """The slot's recorded frames, (T, D) each ((T,) for width 1); the slot starts over."""
        length = int(self.length[slot])
        out = {}
        for name, buffer in self.buffers.items():
            values = buffer[slot, :length].copy()
            out[name] = values[:, 0] if values.shape[1] == 1 else values
        self.length[slot] = 0
        return out
