import numpy as np
import pytest

from paint_data.errors import ConfigError
from paint_data.sim.profiles import ProfileConfig, ramp_scale, sample_plans, wrench_at


def _plans(name, n=1, seed=0, duration=20.0, **kw):
    rngs = [np.random.default_rng([seed, i]) for i in range(n)]
    return sample_plans(ProfileConfig(name=name, **kw), duration, rngs)


def test_ramp_hold_ramp_is_exact_at_the_boundaries():
    T = np.full(7, 20.0)
    t = np.array([0.0, 1.0, 2.0, 10.0, 17.999, 18.0, 19.0])
    s = ramp_scale(t, T, 0.1)
    np.testing.assert_allclose(s, [0.0, 0.5, 1.0, 1.0, 1.0, 1.0, 0.5], atol=1e-3)
    assert s[1] == 0.5 and s[2] == 1.0 and s[5] == 1.0
    np.testing.assert_allclose(ramp_scale(np.array([20.0]), np.array([20.0])), [0.0])


def test_ramp_hold_ramp_wrench_scales_one_target():
    plan = _plans("ramp-hold-ramp", n=3, zero_probability=0.0)
    target = plan.targets[:, 0]
    for t, s in ((0.0, 0.0), (1.0, 0.5), (2.0, 1.0), (12.0, 1.0), (19.0, 0.5)):
        np.testing.assert_allclose(wrench_at(plan, np.full(3, t)), s * target, atol=1e-12)


def test_targets_lie_in_the_paper_ranges_and_zero_episodes_happen():
    plan = _plans("ramp-hold-ramp", n=4000, zero_probability=0.02)
    target = plan.targets[:, 0]
    assert np.all(np.abs(target[:, :2]) <= 40.0) and np.all(np.abs(target[:, 2]) <= 10.0)
    assert target[:, 0].max() > 39.0 and target[:, 2].min() < -9.9
    zero_share = np.mean(np.all(target == 0.0, axis=1))
    assert 0.01 < zero_share < 0.03
    assert np.all(_plans("ramp-hold-ramp", n=20, zero_probability=1.0).targets == 0.0)


def test_sequential_steps_go_fy_then_fx_then_torque():
    plan = _plans("sequential-steps", duration=15.5)
    # rest 0.5 s, then three 5 s steps: sample each step's middle
    w = wrench_at(plan, np.array([0.25]))
    assert np.all(w == 0)
    fy, fx, tz = (wrench_at(plan, np.array([t]))[0] for t in (3.0, 8.0, 13.0))
    assert abs(fy[1]) == 40.0 and fy[0] == 0 and fy[2] == 0
    assert abs(fx[0]) == 40.0 and fx[1] == 0 and fx[2] == 0
    assert abs(tz[2]) == 10.0 and tz[0] == 0 and tz[1] == 0


def test_random_steps_are_piecewise_constant_with_smooth_transitions():
    plan = _plans("random-steps", n=8, duration=30.0, zero_probability=0.0)
    t = np.arange(0, 30.0, 0.02)
    w = np.stack([wrench_at(plan, np.full(8, ti)) for ti in t])  # (T, 8, 3)
    jumps = np.abs(np.diff(w, axis=0)).max()
    assert jumps < 80.0 * np.pi / 2 * 0.02 / 0.5 + 1e-9  # cosine blend of at most 80 N
    constant = np.mean(np.all(np.abs(np.diff(w, axis=0)) < 1e-12, axis=2))
    assert constant > 0.7
    assert len(np.unique(w[:, 0, 0].round(6))) > 3


def test_unknown_profile_names_the_options():
    with pytest.raises(ConfigError, match="unknown profile 'sine'.*ramp-hold-ramp"):
        ProfileConfig(name="sine")


def test_saturating_draws_fill_the_outer_range_and_leave_the_default_draw_alone():
    uniform = _plans("ramp-hold-ramp", n=4000, zero_probability=0.0).targets[:, 0]
    share = np.abs(uniform) / [40.0, 40.0, 10.0]
    assert np.mean(np.all(share >= 0.7, axis=1)) < 0.05  # uniform: 0.3^3 = 2.7 %
    np.testing.assert_array_equal(  # 0 draws exactly as before (no extra random numbers)
        _plans("ramp-hold-ramp", n=50, saturation_probability=0.0).targets, _plans(
            "ramp-hold-ramp", n=50).targets)
    saturated = _plans("ramp-hold-ramp", n=4000, zero_probability=0.0,
                       saturation_probability=0.5).targets[:, 0]
    share = np.abs(saturated) / [40.0, 40.0, 10.0]
    assert np.all(share <= 1.0)
    assert 0.45 < np.mean(np.all(share >= 0.7, axis=1)) < 0.56
    signs = np.sign(saturated[np.all(share >= 0.7, axis=1)])
    assert np.all(np.abs(signs.mean(axis=0)) < 0.1)  # both directions of every axis
    with pytest.raises(ConfigError, match="saturation_probability"):
        ProfileConfig(saturation_probability=1.5)
