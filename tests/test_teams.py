"""Decentralised teams (issue 14): scenes of 1-4 robots, per-robot observations and received
wrenches, decentralised policies, team metrics, team datasets read by lerobot, bad input."""

from itertools import combinations
from pathlib import Path

import numpy as np
import pytest
from cli_run import one_error_line, run_in_process

TEACHER = Path(__file__).resolve().parents[1] / "artifacts" / "teacher" / "teacher.onnx"


def _env(robots=2, preset="long", n=2, seconds=1.0, mass=8.0, **kw):
    from paint_data.sim.env import EnvConfig, TransportEnv
    from paint_data.sim.scene import PayloadConfig

    return TransportEnv(EnvConfig(num_envs=n, episode_seconds=seconds, auto_reset=False,
                                  robots=robots, mass_range_kg=None,
                                  payload=PayloadConfig(preset=preset, mass_kg=mass), **kw))


@pytest.mark.parametrize("preset", ["short", "long", "desk", "sofa", "barrel", "beam", "table"])
def test_every_layout_starts_in_grasp_with_bases_apart(assets, preset):
    """At the initial state every gripper site sits on its grasp site (no weld violation) and
    no two bases are closer than 0.9 m, for every team size the preset holds."""
    import mujoco

    from paint_data.sim.scene import GRASP_LAYOUTS, PayloadConfig, build_scene, grasp_mounts

    payload = PayloadConfig(preset=preset)
    for robots in GRASP_LAYOUTS[preset]:
        scene = build_scene(payload, mounts=grasp_mounts(payload, robots), assets=assets)
        data = mujoco.MjData(scene.model)
        data.qpos[:] = scene.init_qpos
        mujoco.mj_kinematics(scene.model, data)
        for k in range(robots):
            gap = data.site(f"r{k}/grip").xpos - data.site(f"payload/grasp{k}").xpos
            assert np.linalg.norm(gap) < 2e-3, (preset, robots, k, gap)
        bases = [data.body(f"r{k}/body").xpos[:2] for k in range(robots)]
        for a, b in combinations(bases, 2):
            assert np.linalg.norm(a - b) >= 0.9, (preset, robots)


def test_team_snapshot_rows_and_received_wrenches(assets):
    """Robot rows are i * R + k; the snapshot is (n, R, ...); at rest the robots' received
    planar forces add up to the leader's push (Newton, the payload barely accelerating)."""
    from paint_data.policies import make_policy
    from paint_data.sim.math3d import yaw_of

    env = _env(robots=3, seconds=2.0)
    obs = env.reset(seed=1)
    assert obs["policy"].shape[0] == env.rows == 6 and env.robot_rows([1]).tolist() == [3, 4, 5]
    policy = make_policy("zero", env)
    for _ in range(60):
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
    assert reward.shape == (6,) and terminated.shape == (2,) and info["fell"].shape == (2, 3)
    state = env.snapshot
    assert state.base_pos.shape == (2, 3, 3) and state.wrench.shape == (2, 3, 3)
    np.testing.assert_allclose(obs["critic"][:, env.critic_slices()["wrench"]],
                               state.wrench.reshape(6, 3), atol=1e-4)
    yaw = yaw_of(state.base_quat)  # (n, R)
    c, s = np.cos(yaw), np.sin(yaw)
    fx, fy = state.wrench[..., 0], state.wrench[..., 1]
    world = np.stack([c * fx - s * fy, s * fx + c * fy], axis=-1).sum(axis=1)  # (n, 2)
    leader = state.partner_wrench[:, :2]  # what the leader applied during the last step
    assert np.abs(leader).max() > 5.0
    np.testing.assert_allclose(world, leader, atol=4.0)
    # Each robot's noisy wrench observation is its own received wrench plus noise.
    assert np.abs(obs["wrench"] - state.wrench.reshape(6, 3)).max() < 5.0


def test_one_robot_is_the_single_robot_environment(assets):
    """R = 1 keeps the intent as the wrench observation and one row per environment."""
    env = _env(robots=1, preset="short")
    obs = env.reset(seed=2)
    state = env.snapshot
    np.testing.assert_array_equal(state.wrench[:, 0], state.intent)
    assert obs["policy"].shape[0] == env.n


def test_decentralised_by_construction(assets):
    """Changing robot j's observation rows never changes robot i's action in that step, for
    one policy file shared by the team and for a mixed team (teacher + damped arm)."""
    from paint_data.policies import make_policy
    from paint_data.policies.team import team_policy

    env = _env(robots=3, n=2)
    obs = env.reset(seed=4)
    for names in ([f"teacher:{TEACHER}"], [f"teacher:{TEACHER}", "damped-arm", "admittance"]):
        policy = team_policy(names, env, make_policy)
        policy.reset(np.arange(env.rows))
        base = policy.act(obs)
        rng = np.random.default_rng(0)
        for j in range(3):
            policy.reset(np.arange(env.rows))
            changed = {key: value.copy() for key, value in obs.items()}
            rows = env.robot_rows([0, 1]).reshape(2, 3)[:, j]
            for key in changed:
                changed[key][rows] += rng.normal(0, 0.5, changed[key][rows].shape)
            action = policy.act(changed)
            others = np.setdiff1d(np.arange(env.rows), rows)
            np.testing.assert_array_equal(action[others], base[others])
            assert np.abs(action[rows] - base[rows]).max() > 1e-3  # robot j itself reacts


def test_team_rollout_metrics(assets):
    """A 2-robot damped-arm rollout: per-robot trajectories, team metrics in range, the team
    intent alignment of one robot equals Table II's."""
    from paint_data.eval.metrics import episode_metrics
    from paint_data.eval.rollout import team_rollout
    from paint_data.eval.team_metrics import team_metrics
    from paint_data.policies import make_policy

    env = _env(robots=2, seconds=3.0)
    robots = team_rollout(env, make_policy("damped-arm", env), seed=0)
    assert len(robots) == 2 and robots[0].leader_wrench.shape[-1] == 3
    metrics = team_metrics(robots)
    assert 0.0 < metrics["spacing_cov"] < 0.2
    assert -1.0 <= metrics["intent_alignment"] <= 1.0
    assert metrics["success_rate"] == 1.0 and metrics["falls_per_robot"] == [0.0, 0.0]
    single = _env(robots=1, preset="short", seconds=3.0)
    alone = team_rollout(single, make_policy("damped-arm", single), seed=0)
    # Table II reads F in the heading frame of the step's start and v_ee in that of its end;
    # the team metric reads both in the world frame: they differ by one step's turn.
    np.testing.assert_allclose(team_metrics(alone)["intent_alignment"],
                               episode_metrics(alone[0])["intent_alignment"], atol=3e-3)
    assert np.isnan(team_metrics(alone)["spacing_cov"])


def test_team_dataset_loads_in_lerobot_with_the_simulated_values(assets, tmp_path):
    """collect --robots 2 with a mixed team: LeRobotDataset reads every robot's columns, equal
    to a team rollout of the same seeds; MCAP has a topic set per robot; metrics recomputed
    from the dataset equal the rollout's."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from mcap.reader import make_reader

    from paint_data.collect.run import CollectConfig, collect
    from paint_data.eval.rollout import team_rollout, team_trajectories_from_dataset
    from paint_data.policies import make_policy
    from paint_data.policies.team import team_policy

    env_config = _env(robots=2, n=1, seconds=1.0).config
    root = tmp_path / "team"
    collect(CollectConfig(out=str(root), policy=["damped-arm", "admittance"], episodes=2,
                          batch_size=2, env=env_config))
    ds = LeRobotDataset("local/team", root=root)
    names = ds.meta.features["observation.privileged.wrench"]["names"]
    assert names == ["r0.fx", "r0.fy", "r0.tz", "r1.fx", "r1.fy", "r1.tz"]
    env = _env(robots=2, n=2, seconds=1.0)
    policy = team_policy(["damped-arm", "admittance"], env, make_policy)
    robots = team_rollout(env, policy, seed=0)
    frame = ds[10]  # episode 0, frame 10
    for k, traj in enumerate(robots):
        np.testing.assert_allclose(frame["observation.base.twist"][3 * k:3 * k + 3].numpy(),
                                   traj.base_twist[9, 0], atol=1e-5)
    np.testing.assert_allclose(frame["observation.leader.wrench"].numpy(),
                               robots[0].leader_wrench[10, 0], atol=1e-4)
    recomputed = team_trajectories_from_dataset(root)
    np.testing.assert_allclose(recomputed[1].wrench[:40], robots[1].wrench[:40], atol=1e-4)
    # The history loader and the estimator's data read one robot's view, or all pooled.
    from paint_data.datasets.loader import HistoryWindows
    from paint_data.models.estimator_data import EstimatorData

    whole = HistoryWindows(root, 2, ["observation.state"]).table
    view = HistoryWindows(root, 2, ["observation.state", "observation.privileged.wrench"],
                          robot=1)
    wide = np.asarray(whole.column("observation.state").to_pylist())
    np.testing.assert_array_equal(view.column("observation.state"), wide[:, 18:36])
    assert view.column("observation.privileged.wrench").shape[1] == 3
    pooled = EstimatorData(str(root), 2, robot="all")
    assert len(pooled) == 2 * len(wide) and len(pooled.episodes) == 4
    # A team robot's wrench is the one through its grasp: the ``received`` target, computed
    # from the recorded grasp wrench and base heading, is that column for every robot.
    received = EstimatorData(str(root), 2, robot="all", target="received")
    np.testing.assert_allclose(received.wrench, pooled.wrench, atol=1e-3)
    assert np.abs(pooled.wrench).max() > 1.0
    mcap_file = sorted(root.rglob("*.mcap"))[0]
    with open(mcap_file, "rb") as stream:
        topics = {c.topic for c in make_reader(stream).get_summary().channels.values()}
    assert {"/r0/wrench/true", "/r1/wrench/true", "/wrench/leader", "/tf"} <= topics


@pytest.mark.parametrize("args,needle", [
    (["--robots", "0"], "--robots"),
    (["--robots", "9"], "--robots"),
    (["--robots", "4", "--payload", "short"], "short"),
    (["--robots", "2", "--policy", "zero", "--policy", "zero", "--policy", "zero"],
     "--policy"),
])
def test_bad_team_input_is_one_line(tmp_path, args, needle):
    for command in (["eval", "--episodes", "1"], ["collect", "--out", str(tmp_path / "d")]):
        result = run_in_process(*command, *args)
        assert result.returncode == 2, (command, args, result.stderr)
        one_error_line(result, needle)
        assert not (tmp_path / "d").exists()


def test_layouts_figure(tmp_path):
    result = run_in_process("layouts", "--out", str(tmp_path / "layouts.png"))
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "layouts.png").stat().st_size > 20_000


def test_leader_oracle_wrench_is_the_intent_at_each_grasp(assets):
    """team_wrench="leader": each robot's privileged wrench is the leader's intent turned into
    its heading frame, with the moment of the push moved to its own grip."""
    from paint_data.policies import make_policy
    from paint_data.sim.math3d import cross, yaw_of

    env = _env(robots=2, team_wrench="leader")
    obs = env.reset(seed=5)
    policy = make_policy("zero", env)
    for _ in range(40):
        obs, *_ = env.step(policy.act(obs))
    state = env.snapshot
    yaw = yaw_of(state.base_quat)
    c, s = np.cos(yaw), np.sin(yaw)
    fx, fy = state.wrench[..., 0], state.wrench[..., 1]
    world = np.stack([c * fx - s * fy, s * fx + c * fy], axis=-1)  # (n, R, 2)
    leader = state.leader_wrench_world
    np.testing.assert_allclose(world, np.repeat(leader[:, None, :2], 2, axis=1), atol=1e-9)
    arm = state.grip_pos.mean(axis=1, keepdims=True) - state.grip_pos
    force = np.concatenate([leader[:, :2], np.zeros((2, 1))], axis=1)[:, None, :]
    np.testing.assert_allclose(state.wrench[..., 2], leader[:, None, 2] + cross(arm, force)[..., 2],
                               atol=1e-9)


def test_grasp_time_constant_is_checked_and_reaches_the_welds(assets):
    from paint_data.errors import ConfigError
    from paint_data.sim.env import EnvConfig, env_scene
    from paint_data.sim.scene import PayloadConfig

    config = EnvConfig(robots=2, payload=PayloadConfig(preset="long"), grasp_time_constant_s=0.1)
    np.testing.assert_allclose(env_scene(config, assets).model.eq_solref[:, 0], 0.1)
    with pytest.raises(ConfigError, match="grasp time constant"):
        EnvConfig(grasp_time_constant_s=0.001)
