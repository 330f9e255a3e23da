"""The state snapshot helpers (paint_data/sim/state.py)."""

import mujoco
import numpy as np

from paint_data.sim.state import rotation_to_quat


def test_rotation_to_quaternion_matches_mujoco():
    rng = np.random.default_rng(0)
    quats = rng.normal(size=(500, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    quats *= np.sign(quats[:, :1])
    mats = np.zeros((500, 9))
    for quat, mat in zip(quats, mats):
        mujoco.mju_quat2Mat(mat, quat)
    np.testing.assert_allclose(rotation_to_quat(mats.reshape(-1, 3, 3)), quats, atol=1e-12)


def _env(n=2, seconds=1.0, **kw):
    from paint_data.sim.env import EnvConfig, TransportEnv
    from paint_data.sim.scene import PayloadConfig

    return TransportEnv(EnvConfig(num_envs=n, episode_seconds=seconds, auto_reset=False,
                                  mass_range_kg=None, payload=PayloadConfig(mass_kg=4.0),
                                  **kw))


def test_snapshot_is_per_robot_read_only_and_agrees_with_the_observations(assets):
    import pytest

    from paint_data.policies import make_policy

    env = _env()
    obs = env.reset(seed=3)
    policy = make_policy("admittance", env)
    for _ in range(5):
        obs, *_ = env.step(policy.act(obs))
    state = env.snapshot
    assert state is env.snapshot  # built once per step
    assert (state.n_envs, state.n_robots) == (2, 1)
    assert state.base_twist.shape == (2, 1, 3) and state.grasp_wrench.shape == (2, 1, 6)
    assert state.hl_frame.shape == (2, 1, env.embodiment.frame_dim)
    with pytest.raises(ValueError):
        state.base_twist[0, 0, 0] = 1.0
    critic = obs["critic"]
    cols = env.critic_slices()
    np.testing.assert_array_equal(state.intent.astype(np.float32), critic[:, cols["wrench"]])
    np.testing.assert_array_equal(state.base_twist[:, 0].astype(np.float32),
                                  critic[:, cols["base_twist"]])
    np.testing.assert_array_equal(state.grip_offset[:, 0].astype(np.float32),
                                  critic[:, cols["ee_pos"]])
    width = env.embodiment.frame_dim
    np.testing.assert_array_equal(state.hl_frame[:, 0].astype(np.float32),
                                  critic[:, cols["o_trans"]][:, -width:])
    np.testing.assert_array_equal(state.mass_kg, [4.0, 4.0])
    # hand check of two derived quantities from the poses in the snapshot
    yaw = state.base_yaw[:, 0]
    rel = state.grip_pos[:, 0] - state.base_pos[:, 0]
    forward = np.cos(yaw) * rel[:, 0] + np.sin(yaw) * rel[:, 1]
    np.testing.assert_allclose(state.grip_offset[:, 0, 0], forward, atol=1e-12)
    up = 1 - 2 * (state.payload_quat[:, 1] ** 2 + state.payload_quat[:, 2] ** 2)
    np.testing.assert_allclose(np.cos(np.radians(state.payload_tilt_deg)), up, atol=1e-12)
    env.step(policy.act(obs))
    assert env.snapshot is not state and (env.snapshot.episode_step == 6).all()


def test_metrics_recomputed_from_a_dataset_equal_the_evaluation_s(assets, tmp_path):
    """The one recorder: eval and collect record the same frames, so Table II metrics computed
    from a collected dataset equal the evaluation's (each episode's last step left out)."""
    from dataclasses import replace

    from paint_data.collect.recorder import record_episodes
    from paint_data.collect.run import CollectConfig, collect
    from paint_data.datasets.schema import features
    from paint_data.eval.evaluate import evaluate_dataset
    from paint_data.eval.metrics import episode_metrics
    from paint_data.eval.rollout import rollout, trajectory_from_dataset, trajectory_from_frames
    from paint_data.policies import make_policy

    env = _env(n=3, seconds=2.0)
    collect(CollectConfig(out=str(tmp_path / "ds"), policy="damped-arm", episodes=3,
                          batch_size=3, env=replace(env.config, num_envs=1), seed=7,
                          formats=("lerobot",)))
    traj = rollout(env, make_policy("damped-arm", env), seed=7)
    dims = {k: v["shape"][0] for k, v in features().items() if k.startswith(
        ("observation", "action", "next.reward"))}
    batch = record_episodes(env, make_policy("damped-arm", env), dims, seed=7,
                            default_dtype=np.float64)
    without_last = trajectory_from_frames(batch.episodes)
    recorded = trajectory_from_dataset(tmp_path / "ds")
    steps = traj.alive.shape[0]
    assert without_last.alive.shape[0] == steps - 1 and (traj.episode_steps == steps).all()
    for name in ("wrench", "base_twist", "ee_force", "ee_velocity", "ee_offset",
                 "payload_tilt_deg", "base_xy", "reward"):
        full, cut = getattr(traj, name), getattr(without_last, name)
        np.testing.assert_array_equal(full[:steps - 1], cut)  # same frames, bit for bit
        np.testing.assert_allclose(getattr(recorded, name), cut, rtol=1e-5, atol=1e-4)
    ours, theirs = episode_metrics(without_last), episode_metrics(recorded)
    for name, value in ours.items():
        np.testing.assert_allclose(theirs[name], value, rtol=1e-4, atol=1e-5, err_msg=name)
    from_cli = evaluate_dataset(tmp_path / "ds")
    assert list(from_cli["per_mass"]) == ["4"]
    assert from_cli["per_mass"]["4"] == theirs
