"""Small rotation and vector helpers (paint_data/sim/math3d.py)."""

import numpy as np

from paint_data.sim.math3d import cross, quat_rotate_inverse


def test_quat_rotate_inverse_undoes_a_rotation():
    angle = 1.1
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    quat = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])[None]
    v = np.array([[1.0, 2.0, 3.0]])
    back = quat_rotate_inverse(quat, v)
    # rotating back with the conjugate's inverse (i.e. the quaternion itself) restores v
    conj = quat * np.array([1, -1, -1, -1])
    np.testing.assert_allclose(quat_rotate_inverse(conj, back), v, atol=1e-12)
    assert abs(np.linalg.norm(back) - np.linalg.norm(v)) < 1e-12


def test_cross_matches_numpy():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    np.testing.assert_allclose(cross(a, b), np.cross(a, b), atol=1e-15)
