"""Small batched 3-D helpers (numpy's generic ``np.cross`` costs ~40 µs a call on (n, 3))."""

from __future__ import annotations

import numpy as np

__all__ = ["cross", "quat_rotate_inverse"]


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
