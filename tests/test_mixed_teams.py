"""Mixed teams (issue 15): an ``arm`` and a ``legs`` robot on one payload, each running its own
embodiment's policy on its own rows of a padded robot-row layout."""

from pathlib import Path

import numpy as np
import pytest
from cli_run import one_error_line, run_in_process

ROOT = Path(__file__).resolve().parents[1]
ARM_TEACHER = ROOT / "artifacts" / "teacher" / "teacher.onnx"
ARM_STUDENT = ROOT / "artifacts" / "student" / "student.onnx"


def _config(n=2, seconds=1.0, mass=8.0, **kw):
    from paint_data.sim.env import EnvConfig
    from paint_data.sim.scene import PayloadConfig

    return EnvConfig(num_envs=n, episode_seconds=seconds, auto_reset=False, robots=2,
                     team_embodiments=("arm", "legs"), mass_range_kg=None,
                     payload=PayloadConfig(preset="long", mass_kg=mass), **kw)


@pytest.fixture(scope="module")
def mixed_env(assets):
    from paint_data.sim.env import TransportEnv

    return TransportEnv(_config())


def test_the_payload_starts_level_on_both_carriers_with_a_drop_handle(assets):
    """At the initial state the arm's gripper holds the drop handle's grasp site and the legs
    robot's mount its own, the payload is level at the mount's height, and the bases are apart
    (end to end: the arm at the -x end, the legs robot under the payload)."""
    import mujoco

    from paint_data.sim import spot_constants as spot
    from paint_data.sim.env import env_scene

    scene = env_scene(_config(), assets)
    assert scene.embodiments == ("arm", "legs") and scene.mixed
    assert scene.carrier_body_of(0) == spot.GRIPPER_BODY
    assert scene.carrier_body_of(1) == spot.BASE_BODY
    data = mujoco.MjData(scene.model)
    data.qpos[:] = scene.init_qpos
    mujoco.mj_kinematics(scene.model, data)
    for k in range(2):
        gap = data.site(f"r{k}/grip").xpos - data.site(f"payload/grasp{k}").xpos
        assert np.linalg.norm(gap) < 2e-3, (k, gap)
    drop = scene.grip_offsets[1, 2] - scene.grip_offsets[0, 2]
    assert 0.15 < drop < 0.3  # the mount sits ~0.22 m above the arm's grip
    top = data.body("payload").xpos[2]
    assert top == pytest.approx(data.site("r1/grip").xpos[2], abs=1e-6)
    assert data.site("payload/grasp0").xpos[2] == pytest.approx(top - drop, abs=1e-6)
    assert scene.model.geom("payload/handle0").contype == 0  # drawn, colliding with nothing
    bases = [data.body(f"r{k}/body").xpos[:2] for k in range(2)]
    assert bases[0][0] < -1.5 and np.linalg.norm(bases[0] - bases[1]) > 1.5


def test_rows_are_padded_and_each_member_sees_its_own_layout(mixed_env):
    """The team's frames are the widest embodiment's (36, the arm's 18 channels then zeros)
    and its actions the widest (9); a member's view cuts its rows back to its embodiment."""
    env = mixed_env
    assert env.embodiment is None and (env.frame_dim, env.action_dim) == (36, 9)
    obs = env.reset(seed=3)
    h = env.config.history
    frames = obs["policy"].reshape(env.rows, h, 36)
    assert np.all(frames[0::2, :, 18:] == 0) and np.any(frames[0::2, :, :18] != 0)
    assert np.any(frames[1::2, :, 18:] != 0)
    arm, legs = env.member(0), env.member(1)
    assert (arm.embodiment.name, legs.embodiment.name) == ("arm", "legs")
    own = arm.observation({key: value[0::2] for key, value in obs.items()})
    assert own["policy"].shape == (env.n, h * 18)
    np.testing.assert_array_equal(own["policy"].reshape(env.n, h, 18), frames[0::2, :, :18])
    assert own["critic"].shape[1] == arm.critic_slices()["payload_height"].stop
    np.testing.assert_array_equal(own["wrench"], obs["wrench"][0::2])
    assert legs.observation({key: value[1::2] for key, value in obs.items()})[
        "policy"].shape == (env.n, h * 36)
    padded = legs.padded_action(np.full((env.n, 3), 0.5))
    assert padded.shape == (env.n, 9) and np.all(padded[:, 3:] == 0)
    # the legs row's arm stays stowed whatever its padding columns hold
    action = np.ones((env.rows, 9))
    _, arm_targets = env.decode_action(action)
    from paint_data.sim import spot_constants as spot
    np.testing.assert_array_equal(arm_targets[1::2], np.tile(spot.ARM_STOWED, (env.n, 1)))
    assert np.all(arm_targets[0::2] != spot.ARM_STOWED)


def test_each_robot_acts_on_its_own_rows_alone(mixed_env):
    """With an arm policy file on robot 0 and admittance on the legs robot, changing robot 1's
    observation never changes robot 0's action, and the reverse."""
    from paint_data.policies import make_policy
    from paint_data.policies.team import TeamPolicy, team_policy

    env = mixed_env
    policy = team_policy([f"teacher:{ARM_TEACHER}", "admittance"], env, make_policy)
    assert isinstance(policy, TeamPolicy) and policy.members is not None
    obs = env.reset(seed=4)
    base = policy.act(obs)
    assert base.shape == (env.rows, 9) and np.all(base[1::2, 3:] == 0)
    for robot in (0, 1):
        changed = {key: value.copy() for key, value in obs.items()}
        for key in changed:
            changed[key][robot::2] += 0.5
        moved = policy.act(changed)
        other = 1 - robot
        np.testing.assert_array_equal(moved[other::2], base[other::2])
        assert not np.array_equal(moved[robot::2], base[robot::2])


def test_a_mixed_team_carries_8_kg_where_the_leader_pushes(assets):
    """Admittance on both robots (each in its own embodiment's layout) follows a forward push
    for 6 s: no fall, the payload moves forward, and it stays within 10 deg of level."""
    from paint_data.policies import make_policy
    from paint_data.policies.team import team_policy
    from paint_data.sim.env import TransportEnv
    from paint_data.sim.profiles import ProfileConfig

    env = TransportEnv(_config(n=2, seconds=6.0,
                               profile=ProfileConfig(name="ramp-hold-ramp")))
    obs = env.reset(seed=2)
    policy = team_policy(["admittance"], env, make_policy)
    start = env.snapshot.payload_pos.copy()
    tilts = []
    for _ in range(env.config.max_steps - 1):
        obs, _, terminated, _, _ = env.step(policy.act(obs))
        assert not terminated.any()
        tilts.append(env.snapshot.payload_tilt_deg)
    moved = np.linalg.norm(env.snapshot.payload_pos[:, :2] - start[:, :2], axis=1)
    assert np.all(moved > 0.3), moved
    assert np.max(tilts) < 10.0


def test_homogeneous_team_embodiments_are_that_homogeneous_team():
    config = _config().__class__(robots=2, team_embodiments=("legs", "legs"),
                                 payload=_config().payload)
    assert config.embodiment == "legs" and config.team_embodiments == () and not config.mixed


@pytest.mark.parametrize("kwargs, needle", [
    (dict(team_embodiments=("arm", "legs", "arm"), robots=3), "no mixed-team layout"),
    (dict(team_embodiments=("arm",), robots=2), "1 team embodiments"),
    (dict(team_embodiments=("arm", "wheels"), robots=2), "unknown embodiment 'wheels'"),
])
def test_bad_mixed_teams_are_refused_with_the_reason(kwargs, needle):
    from paint_data.errors import ConfigError
    from paint_data.sim.env import EnvConfig
    from paint_data.sim.scene import PayloadConfig

    with pytest.raises(ConfigError, match=needle):
        EnvConfig(payload=PayloadConfig(preset="long"), **kwargs)
    with pytest.raises(ConfigError, match="no mixed-team layout for arm\\+legs on the 'short'"):
        EnvConfig(robots=2, team_embodiments=("arm", "legs"))


def test_eval_runs_a_mixed_team_and_refuses_a_file_on_the_wrong_robot(tmp_path):
    """``eval --team-embodiments arm,legs`` reports the team metrics; an arm file given to the
    legs robot is refused with the reason (exit 2), as are collect and an estimator."""
    import json

    team = ["eval", "--team-embodiments", "arm,legs", "--payload", "long", "--masses", "8",
            "--episodes", "1", "--episode-seconds"]
    result = run_in_process(*team, "2", "--policy", f"student:{ARM_STUDENT}",
                            "--policy", "admittance", "--json", timeout=120)
    assert result.returncode == 0, result.stderr
    metrics = json.loads(result.stdout)["per_mass"]["8"]
    assert {"spacing_cov", "payload_alignment", "success_rate"} <= set(metrics)
    one_error_line(run_in_process(*team, "1", "--policy", "admittance",
                                  "--policy", f"student:{ARM_STUDENT}"),
                   "'arm' embodiment, the environment is 'legs'")
    one_error_line(run_in_process(*team, "1", "--policy", f"student:{ARM_STUDENT}",
                                  "--policy", "admittance", "--estimator",
                                  str(ROOT / "artifacts" / "estimator" / "estimator.onnx")),
                   "--estimator serves one embodiment")
    one_error_line(run_in_process(*team, "1", "--embodiment", "legs"),
                   "--embodiment (every robot) or --team-embodiments")
    yaml = tmp_path / "mixed.yaml"
    yaml.write_text("team_embodiments: [arm, legs]\nrobots: 2\npayload: {preset: long}\n")
    one_error_line(run_in_process("collect", "--out", str(tmp_path / "d"), "--robots", "2",
                                  "--payload", "long", "--episodes", "1",
                                  "--config", str(yaml)), "mixed teams run in")
    assert not (tmp_path / "d").exists()
