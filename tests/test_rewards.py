import numpy as np

from paint_data.sim.rewards import RewardConfig, RewardInputs, compute_rewards


def _inputs():
    return RewardInputs(
        wrench=np.array([[20.0, -10.0, 5.0]]),
        base_lin_vel=np.array([[0.3, -0.1]]),
        base_yaw_rate=np.array([0.2]),
        payload_height=np.array([0.30]),
        joint_torque=np.array([[10.0, -20.0, 30.0]]),
        joint_vel=np.array([[1.0, 2.0, 0.0]]),
        joint_acc=np.array([[10.0, 0.0, -20.0]]),
        action=np.array([[0.5, -0.5, 0.0, 0, 0, 0, 0, 0, 1.0]]),
        prev_action=np.array([[0.0, -0.5, 0.5, 0, 0, 0, 0, 0, 1.0]]),
        terminated=np.array([True]),
        arm_q=np.array([[0.3, -0.9, 1.8, 0.4, -0.9, 0.0]]),
        arm_default=np.array([0.0, -0.9, 1.8, 0.0, -0.9, 0.0]),
        payload_tilt=np.array([0.2]),
    )


def _repeated(x: RewardInputs, n: int) -> RewardInputs:
    """``x`` (one environment) as ``n`` identical environments."""
    for name, value in vars(x).items():
        if name != "arm_default":
            setattr(x, name, np.repeat(value, n, axis=0))
    return x


def test_every_reward_term_matches_a_hand_computed_value():
    dt = 0.02
    total, terms = compute_rewards(_inputs(), RewardConfig(payload_tilt=-1.5), dt)
    # force: F/40 = (0.5, -0.25); error (0.2, -0.15); |e|^2 = 0.0625
    expected = {
        "force_tracking": 2e-2 * dt * np.exp(-0.0625 / 0.25),
        # torque: 5/10 - 0.2 = 0.3 -> 0.09
        "torque_tracking": 1e-2 * dt * np.exp(-0.09 / 0.25),
        # height 0.30 above h_max 0.25 by 0.05 -> 0.0025
        "payload_height": -3e-3 * dt * 0.0025,
        "joint_torque": -2e-9 * dt * (100 + 400 + 900),
        # qd^2 = 5; 0.00025 * qdd^2 = 0.00025 * 500 = 0.125
        "joint_dof": -2e-4 * dt * 5.125,
        # (a - a_prev)^2 = 0.25 + 0 + 0.25 = 0.5; 0.5 * a^2 = 0.5 * (0.25 + 0.25 + 1) = 0.75
        "action": -2e-4 * dt * 1.25,
        "termination": -50.0,
        "arm_posture": -3e-3 * dt * 0.5,
        "payload_tilt": -1.5 * dt * 0.2,  # not in Table I: the default weight is 0
    }
    assert set(terms) == set(expected)
    for name, value in expected.items():
        np.testing.assert_allclose(terms[name], [value], rtol=1e-12, err_msg=name)
    np.testing.assert_allclose(total, [sum(expected.values())], rtol=1e-12)


def test_tracking_rewards_are_positive_and_maximal_when_following():
    x = _inputs()
    x.base_lin_vel = x.wrench[:, :2] / 40.0
    x.base_yaw_rate = x.wrench[:, 2] / 10.0
    _, terms = compute_rewards(x, RewardConfig(), 0.02)
    np.testing.assert_allclose(terms["force_tracking"], [2e-2 * 0.02])
    np.testing.assert_allclose(terms["torque_tracking"], [1e-2 * 0.02])


def test_payload_height_inside_the_band_costs_nothing():
    x = _repeated(_inputs(), 4)
    x.payload_height = np.array([0.05, 0.15, 0.25, 0.0])
    _, terms = compute_rewards(x, RewardConfig(), 0.02)
    np.testing.assert_allclose(terms["payload_height"], [0, 0, 0, -3e-3 * 0.02 * 0.05**2])


def test_payload_tilt_is_off_by_default():
    _, terms = compute_rewards(_inputs(), RewardConfig(), 0.02)
    assert terms["payload_tilt"] == 0.0  # Table I has no tilt term


def test_payload_tilt_free_band_costs_nothing_below_it_and_the_excess_beyond():
    x = _repeated(_inputs(), 3)
    x.payload_tilt = np.radians([2.0, 4.0, 10.0])
    _, terms = compute_rewards(x, RewardConfig(payload_tilt=-2.0, tilt_free_deg=4.0), 0.02)
    np.testing.assert_allclose(terms["payload_tilt"], -2.0 * 0.02 * np.radians([0, 0, 6.0]),
                               atol=1e-15)
