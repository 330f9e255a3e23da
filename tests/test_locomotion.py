import numpy as np
import pytest

from paint_data.sim import spot_constants as spot
from paint_data.sim.env import EnvConfig, TransportEnv
from paint_data.sim.locomotion import CommandEnvelope, Locomotion
from paint_data.sim.profiles import ProfileConfig
from paint_data.sim.scene import PayloadConfig
from paint_data.sim.terrain import TerrainConfig


def test_observation_layout_is_exactly_the_documented_one(assets):
    ll = Locomotion(assets.locomotion_onnx, 1)
    rng = np.random.default_rng(0)
    q, qd = rng.normal(size=(1, 19)), rng.normal(size=(1, 19))
    yaw = 0.7
    quat = np.array([[np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]])
    v_world = np.array([[1.0, 0.0, 0.2]])
    w_body = np.array([[0.1, 0.2, 0.3]])
    cmd, arm = np.array([[0.5, -0.2, 0.3]]), rng.normal(size=(1, 6))
    ll.prev_action[:] = np.arange(12)
    obs = ll.observe(q, qd, quat, v_world, w_body, cmd, arm)[0]
    np.testing.assert_allclose(obs[0:3], [np.cos(yaw), -np.sin(yaw), 0.2], atol=1e-6)
    np.testing.assert_allclose(obs[3:6], w_body[0], atol=1e-7)
    np.testing.assert_allclose(obs[6:9], [0, 0, -1], atol=1e-7)
    np.testing.assert_allclose(obs[9:12], cmd[0], atol=1e-7)
    np.testing.assert_allclose(obs[12:18], arm[0], atol=1e-6)
    assert obs[18] == 0 and np.all(obs[19:31] == 0)
    np.testing.assert_allclose(obs[31:34], [0, 0, 0.52], atol=1e-7)
    order = [12, 0, 3, 6, 9, 13, 1, 4, 7, 10, 14, 2, 5, 8, 11, 15, 16, 17, 18]
    offsets = [0, .12, -.12, .12, -.12, -.9, .5, .5, .5, .5, 1.8, -1, -1, -1, -1, 0, -.9, 0, -1.54]
    np.testing.assert_allclose(obs[34:53], q[0, order] - offsets, atol=1e-6)
    np.testing.assert_allclose(obs[53:72], qd[0, order], atol=1e-6)
    np.testing.assert_allclose(obs[72:84], np.arange(12), atol=1e-7)


def test_targets_reorder_scale_and_pass_the_arm_through(assets):
    ll = Locomotion(assets.locomotion_onnx, 3)
    obs = np.random.default_rng(1).normal(size=(3, 84)).astype(np.float32)
    arm = np.full((3, 6), 0.25)
    targets = ll.targets(obs, arm)
    raw = ll.prev_action  # the policy's raw output, policy order
    legs = np.array([.12, -.12, .12, -.12, .5, .5, .5, .5, -1, -1, -1, -1])
    order = [0, 4, 8, 1, 5, 9, 2, 6, 10, 3, 7, 11]
    np.testing.assert_allclose(targets[:, :12], raw[:, order] * 0.2 + legs[order], atol=1e-6)
    np.testing.assert_allclose(targets[:, 12:18], arm)
    assert np.all(targets[:, 18] == 0)
    single = Locomotion(assets.locomotion_onnx, 1)
    for i in range(3):  # batching does not change a row's answer beyond float rounding
        np.testing.assert_allclose(single.targets(obs[i:i + 1], arm[i:i + 1]), targets[i:i + 1],
                                   atol=1e-5)


def test_envelope_clips_per_axis_and_combined():
    env = CommandEnvelope(1.0, 0.5, 1.0, 1.0, combined=1.0)
    out = env.clip(np.array([[2.0, 0.0, 0.0], [-2.0, 0.0, 0.0], [0.6, 0.0, 0.8],
                             [0.3, 0.3, 0.3]]))
    np.testing.assert_allclose(out[0], [1.0, 0, 0])
    np.testing.assert_allclose(out[1], [-0.5, 0, 0])
    np.testing.assert_allclose(out[2], [0.6, 0, 0.8])  # demand exactly 1
    np.testing.assert_allclose(out[3], [0.3, 0.3, 0.3])
    far = env.clip(np.array([[1.0, 1.0, 1.0]]))[0]
    assert abs(far[0] ** 2 + far[1] ** 2 + far[2] ** 2 - 1.0) < 1e-9


@pytest.mark.parametrize("terrain", [TerrainConfig(kind="flat"),
                                     TerrainConfig(kind="rough", rough_amplitude_m=0.05)])
def test_ll_tracks_half_a_metre_per_second_for_ten_seconds(terrain):
    env = TransportEnv(EnvConfig(
        num_envs=2, episode_seconds=12.0, terrain=terrain, auto_reset=False,
        mass_range_kg=None, payload=PayloadConfig(mass_kg=2.0), initial_yaw_range_rad=0.0,
        profile=ProfileConfig(force_max_n=0.0, torque_max_nm=0.0)))
    env.reset(seed=0)
    action = env.encode_action(np.array([[0.5, 0.0, 0.0]] * 2), np.tile(spot.ARM_DEFAULT, (2, 1)))
    start = None
    for step in range(int(11.0 / env.dt)):
        _, _, terminated, _, _ = env.step(action)
        assert not terminated.any()
        if step == int(1.0 / env.dt) - 1:
            start = env.snapshot.base_pos[:, 0, :2].copy()
    travelled = np.linalg.norm(env.snapshot.base_pos[:, 0, :2] - start, axis=1)
    speed = travelled / 10.0
    assert np.all(np.abs(speed - 0.5) <= 0.15 * 0.5), speed
