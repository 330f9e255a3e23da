"""Partners whose wrench emerges from walking a hidden path (issue 16): the reference, the
recorded intent is the applied wrench, determinism, the partner metrics, datasets, bad input."""

from pathlib import Path

import numpy as np
import pytest
from cli_run import one_error_line, run_in_process

TEACHER = Path(__file__).resolve().parents[1] / "artifacts" / "teacher" / "teacher.onnx"


def _env(kind="impedance-leader", n=3, seconds=2.0, **kw):
    from paint_data.sim.env import EnvConfig, TransportEnv
    from paint_data.sim.leaders import LeaderConfig
    from paint_data.sim.scene import PayloadConfig

    return TransportEnv(EnvConfig(num_envs=n, episode_seconds=seconds, auto_reset=False,
                                  leader=LeaderConfig(kind=kind), mass_range_kg=None,
                                  payload=PayloadConfig(mass_kg=4.0), **kw))


def test_minimum_jerk_reference_passes_its_waypoints_at_rest():
    from paint_data.sim.leaders import LeaderConfig, reference_at, sample_leader_plans

    config = LeaderConfig(kind="impedance-leader")
    plan = sample_leader_plans(config, 20.0, 0.02, [np.random.default_rng(k) for k in range(4)])
    for s in range(4):
        position, velocity, heading = reference_at(plan, plan.knots_t[:, s])
        np.testing.assert_allclose(position, plan.waypoints[:, s], atol=1e-9)
        np.testing.assert_allclose(velocity, 0.0, atol=1e-9)
        np.testing.assert_allclose(heading, plan.headings[:, s], atol=1e-9)
    t = np.linspace(0, 20, 2001)
    speeds = [np.linalg.norm(reference_at(plan, np.full(4, x))[1], axis=1) for x in t]
    assert 0.1 < np.max(speeds) <= config.speed_range_m_s[1] + 1e-9  # peak = drawn speed
    walker = sample_leader_plans(LeaderConfig(kind="human-walker"), 20.0, 0.02,
                                 [np.random.default_rng(k) for k in range(20)])
    assert walker.delay_steps.min() >= 7 and walker.delay_steps.max() <= 15  # 150-300 ms


@pytest.mark.parametrize("kind", ["impedance-leader", "human-walker", "robot-leader"])
def test_recorded_intent_is_the_wrench_the_leader_applies(assets, kind):
    """The intent a snapshot shows for the next step is what that step applies at the handle:
    its planar force equals the payload's applied planar force (the partner's xfrc row)."""
    from paint_data.policies import make_policy

    env = _env(kind)
    obs = env.reset(seed=7)
    policy = make_policy(f"teacher:{TEACHER}", env)
    for _ in range(30):
        before = env.snapshot.leader_wrench_world.copy()
        obs, *_ = env.step(policy.act(obs))
        np.testing.assert_allclose(env.snapshot.partner_wrench[:, :2], before[:, :2],
                                   atol=1e-9)
    state = env.snapshot
    assert np.abs(state.intent[:, :2]).max() > 0.5  # the leader does push
    assert np.all(np.isfinite(state.leader_reference))
    np.testing.assert_array_equal(obs["critic"][:, env.critic_slices()["wrench"]],
                                  state.intent.astype(np.float32))


def test_emergent_episodes_are_a_function_of_their_seed(assets):
    """Episode i is the same whether it runs in slot 0 of a batch of 1 or slot 2 of 3."""
    from paint_data.policies import make_policy

    def run(env, first):
        obs = env.reset(seed=3, first_episode=first)
        policy = make_policy("damped-arm", env)
        for _ in range(25):
            obs, *_ = env.step(policy.act(obs))
        return env.snapshot.intent.copy(), env.snapshot.qpos.copy()

    batch = run(_env("human-walker", n=3), 0)
    alone = run(_env("human-walker", n=1), 2)
    np.testing.assert_allclose(batch[0][2], alone[0][0], atol=1e-9)
    np.testing.assert_allclose(batch[1][2], alone[1][0], atol=1e-9)


def test_sparc_orders_smooth_and_jerky_profiles():
    from paint_data.eval.partner_metrics import sparc

    t = np.linspace(0, 1, 51)
    smooth = 30 * t**2 - 60 * t**3 + 30 * t**4  # a minimum-jerk speed profile
    assert -1.8 < sparc(smooth) < -1.4
    jerky = smooth + 0.3 * np.sin(2 * np.pi * 8 * t)
    assert sparc(jerky) < sparc(smooth) - 0.5


def test_eval_and_collect_with_a_partner(assets, tmp_path):
    """eval --partner reports the leader's effort and path deviation; collect --partner records
    the leader's wrench and reference, read back by lerobot and the trajectory loader."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from paint_data.eval.rollout import trajectory_from_dataset

    result = run_in_process("eval", "--policy", "damped-arm", "--partner", "human-walker",
                            "--masses", "4", "--episodes", "2", "--episode-seconds", "3",
                            "--json", timeout=300)
    assert result.returncode == 0, result.stderr
    import json

    metrics = json.loads(result.stdout)["per_mass"]["4"]
    assert metrics["leader_force_mean_n"] > 0 and 0 <= metrics["path_deviation_m"] < 2
    root = tmp_path / "walker"
    result = run_in_process("collect", "--out", str(root), "--partner", "robot-leader",
                            "--episodes", "2", "--episode-seconds", "2", "--formats",
                            "lerobot", timeout=300)
    assert result.returncode == 0, result.stderr
    ds = LeRobotDataset("local/walker", root=root)
    assert ds.meta.features["observation.leader.reference"]["names"] == ["x", "y", "heading"]
    traj = trajectory_from_dataset(root)
    assert traj.leader_reference is not None and np.abs(traj.leader_wrench).max() > 0


def test_bad_partner_input_is_one_line(tmp_path):
    result = run_in_process("eval", "--partner", "nobody")
    one_error_line(result, "--partner")
    config = tmp_path / "bad.yaml"
    config.write_text("leader:\n  kind: human-walker\n  stiffness_scale: -2\n")
    result = run_in_process("eval", "--config", str(config), "--episodes", "1")
    one_error_line(result, "stiffness_scale")
    config.write_text("partner:\n  stiffness_n_per_m: -5\n")
    result = run_in_process("collect", "--out", str(tmp_path / "d"), "--config", str(config))
    one_error_line(result, "stiffness")
    assert not (tmp_path / "d").exists()


def test_report_has_partner_and_team_sections(tmp_path):
    from paint_data.eval.report import build_report

    for name, table in (("partners", "matrix.md"), ("teams", "scalability.md")):
        run = tmp_path / name
        run.mkdir()
        (run / table).write_text("| partner | effort |\n|---|---|\n| human-walker | 11.0 |\n")
    html = build_report([tmp_path / "partners", tmp_path / "teams"], tmp_path / "r.html")
    text = html.read_text()
    assert "Partner matrix" in text and "Teams: scalability" in text and "human-walker" in text
