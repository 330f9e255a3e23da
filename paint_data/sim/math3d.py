"""Small batched 3-D helpers (numpy's generic ``np.cross`` costs ~40 µs a call on (n, 3))."""

from __future__ import annotations

import numpy as np

__all__ = ["cross", "quat_rotate_inverse", "quat_mul", "tilt_of", "world_to_heading", "wrap_angle",
           "yaw_of"]


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of (..., 3) arrays (broadcasting like ``np.cross``)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def quat_rotate_inverse(quat_wxyz: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """Rotate world vectors into the frames given by unit quaternions; shapes (..., 4), (..., 3)."""
    w = quat_wxyz[..., :1]
    xyz = quat_wxyz[..., 1:]
    t = 2.0 * cross(xyz, vec)
    return vec - w * t + cross(xyz, t)


def yaw_of(quat_wxyz: np.ndarray) -> np.ndarray:
    """Heading (rad) of (..., 4) wxyz quaternions."""
    w, x, y, z = (quat_wxyz[..., k] for k in range(4))
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def tilt_of(quat_wxyz: np.ndarray) -> np.ndarray:
    """Tilt from level (rad) of (..., 4) wxyz quaternions: the angle between the body's z axis
    and the vertical."""
    up_z = 1.0 - 2.0 * (quat_wxyz[..., 1] ** 2 + quat_wxyz[..., 2] ** 2)
    return np.arccos(np.clip(up_z, -1.0, 1.0))


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (angle + np.pi) % (2 * np.pi) - np.pi


def world_to_heading(vec: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Rotate (n, 3) world vectors into the heading frame of yaw (n,) rad."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * vec[:, 0] + s * vec[:, 1], -s * vec[:, 0] + c * vec[:, 1], vec[:, 2]],
                    axis=1)


def quat_mul(out: np.ndarray, a: np.ndarray, b: np.ndarray) -> None:
    """Hamilton product of (n, 4) wxyz quaternions, written into ``out``."""
    aw, ax, ay, az = a.T
    bw, bx, by, bz = b.T
    out[:, 0] = aw * bw - ax * bx - ay * by - az * bz
    out[:, 1] = aw * bx + ax * bw + ay * bz - az * by
    out[:, 2] = aw * by - ax * bz + ay * bw + az * bx
    out[:, 3] = aw * bz + ax * by - ay * bx + az * bw
