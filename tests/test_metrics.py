import numpy as np
import pytest

from paint_data.eval.metrics import episode_metrics, hold_mask
from paint_data.eval.rollout import Trajectory


def _trajectory(T=200, n=2):
    z = lambda *shape: np.zeros((T, n) + shape)  # noqa: E731
    wrench = z(3)
    wrench[:, :, 0] = 20.0  # constant 20 N forward, tau 5 N·m
    wrench[:, :, 2] = 5.0
    wrench[:50] = 0.0  # rest, then a step at t = 1 s
    twist = z(3)
    twist[:, :, 0] = 0.4  # error 0.1 m/s where F = 20 N, 0.4 where F = 0
    twist[:, :, 2] = 0.3  # error 0.2 rad/s where tau = 5, 0.3 where tau = 0
    ee_velocity = z(3)
    ee_velocity[:, 0, 0] = 1.0  # episode 0 moves along F: cos = 1
    ee_velocity[:, 1, 1] = 1.0  # episode 1 moves across F: cos = 0
    ee_offset = z(2)
    ee_offset[:, :, 0] = 1.0  # gripper 1 m ahead of the base
    # the base faces world +y, so the heading frame's x is world y: the gripper pulls back
    # with 18 N (and lifts with 4 N) against the partner's 20 N push, leaving 2 N beyond it
    base_yaw = np.full((T, n), np.pi / 2)
    ee_force = z(3)
    ee_force[:, :, 1] = -18.0
    ee_force[:, :, 2] = 4.0
    ee_torque = z(3)
    ee_torque[:, :, 2] = -4.5  # against the intent's 5 N·m: 0.5 N·m beyond it
    alive = np.ones((T, n), bool)
    alive[150:, 1] = False  # episode 1 fell at step 150
    tilt = np.full((T, n), 3.0)
    return Trajectory(time_s=np.arange(T) * 0.02, alive=alive, base_xy=z(2), payload_xy=z(2),
                      partner_xy=z(2), base_yaw=base_yaw, base_command=z(3), base_twist=twist,
                      wrench=wrench,
                      ee_force=ee_force, ee_torque=ee_torque, ee_velocity=ee_velocity,
                      ee_offset=ee_offset,
                      payload_tilt_deg=tilt, reward=np.zeros((T, n)), reward_terms={},
                      mass_kg=np.array([2.0, 2.0]), reason=["timeout", "fall"],
                      episode_steps=np.array([200, 150]))


def test_metrics_on_a_hand_built_trajectory():
    traj = _trajectory()
    m = episode_metrics(traj, dt=0.02)
    alive_steps = 200 + 150
    rest = 50 * 2
    lin = (rest * 0.4 + (alive_steps - rest) * 0.1) / alive_steps
    ang = (rest * 0.3 + (alive_steps - rest) * 0.2) / alive_steps
    assert abs(m["lin_tracking_error"] - lin) < 1e-12
    assert abs(m["ang_tracking_error"] - ang) < 1e-12
    assert abs(m["ee_force"] - 2.0) < 1e-9 and abs(m["ee_torque"] - 0.5) < 1e-9
    assert abs(m["ee_force_total"] - np.hypot(18.0, 4.0)) < 1e-9
    assert abs(m["ee_torque_total"] - 4.5) < 1e-9
    # cos = 1 over episode 0's 150 forced steps, 0 over episode 1's 100
    assert abs(m["intent_alignment"] - 150 / 250) < 1e-12
    # an exact follower turns at 0.5 rad/s, swinging the gripper 0.5 m/s sideways while going
    # 0.5 m/s forward: cos 45 deg
    assert abs(m["alignment_ceiling"] - np.sqrt(0.5)) < 1e-12
    assert abs(m["base_alignment"] - 1.0) < 1e-12  # the base moves along F in both episodes
    assert m["fall_rate"] == 0.5
    assert m["payload_tilt_deg"] == 3.0


def test_hold_phase_starts_after_the_wrench_settles():
    wrench = _trajectory().wrench
    hold = hold_mask(wrench, dt=0.02, settle_s=1.0)
    assert not hold[:100].any() and hold[100:].all()


def test_standard_errors_come_from_the_spread_over_episodes():
    from paint_data.eval.metrics import episode_standard_errors

    se = episode_standard_errors(_trajectory(), dt=0.02)
    # intent alignment is 1 in episode 0 and 0 in episode 1: std 0.707, over sqrt(2)
    assert abs(se["intent_alignment"] - 0.5) < 1e-12
    assert abs(se["fall_rate"] - 0.5 / np.sqrt(2)) < 1e-12  # p = 0.5 over 2 episodes
    assert se["ee_force"] == 0.0 and se["base_alignment"] == 0.0


def test_carrying_speed_is_the_median_payload_speed_over_1_s_windows():
    """Episode 0 stands (150 one-second windows at 0 m/s), episode 1 carries at 0.1 m/s with a
    5 cm, 2 Hz sway on top until it falls at step 150 (100 windows of 0.1 m/s: the sway, a
    whole number of periods per window, cancels). The median over the 250 windows is 0; over
    the moving ones it is 0.1 m/s."""
    from paint_data.eval.partner_metrics import partner_metrics

    traj = _trajectory()
    traj.alive[:, 0] = True
    t = np.arange(traj.alive.shape[0]) * 0.02
    traj.payload_xy[:, 1, 0] = 0.1 * t + 0.05 * np.sin(2 * np.pi * 2.0 * t)
    traj.leader_wrench = traj.wrench.copy()
    m = partner_metrics(traj, dt=0.02)
    assert m["carrying_speed_p50_m_s"] == pytest.approx(0.0, abs=1e-12)
    assert m["carrying_speed_moving_p50_m_s"] == pytest.approx(0.1, abs=1e-9)
