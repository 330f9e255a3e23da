import numpy as np
import pytest

from paint_data.errors import ConfigError
from paint_data.policies import POLICIES, make_policy
from paint_data.sim import spot_constants as spot
from paint_data.sim.env import TERMINATION_REASONS, EnvConfig, TransportEnv
from paint_data.sim.profiles import ProfileConfig
from paint_data.sim.rewards import RewardConfig
from paint_data.sim.scene import PayloadConfig


def _run(env, policy, steps, seed):
    obs = env.reset(seed=seed)
    trace = [obs["policy"].copy()]
    for _ in range(steps):
        obs, reward, *_ = env.step(policy.act(obs))
        trace.append(np.concatenate([obs["policy"], obs["critic"], reward[:, None]], axis=1))
    return trace


@pytest.fixture(scope="module")
def env():
    return TransportEnv(EnvConfig(num_envs=4, history=3, episode_seconds=2.0))


def test_observation_groups_have_the_documented_shapes(env):
    obs = env.reset(seed=0)
    assert obs["policy"].shape == (4, 3 * 18) and obs["policy"].dtype == np.float32
    assert obs["wrench"].shape == (4, 3)
    slices = env.critic_slices()
    assert obs["critic"].shape == (4, max(s.stop for s in slices.values()))
    # at reset the history is padded with the first frame: arm at the default pose
    frames = obs["critic"][:, slices["o_trans"]].reshape(4, 3, 18)
    np.testing.assert_allclose(frames[:, :, :6], np.broadcast_to(spot.ARM_DEFAULT, (4, 3, 6)),
                               atol=1e-6)
    np.testing.assert_allclose(frames[:, :, 12:], np.broadcast_to(spot.ARM_DEFAULT, (4, 3, 6)),
                               atol=1e-6)


def test_critic_payload_tilt_appends_the_tilt_and_changes_nothing_else(env):
    """The opt-in column is the payload's angle from level (rad), read from its quaternion;
    the rest of the critic, the policy observation and the reward are those without it."""
    from paint_data.sim.math3d import tilt_of

    tilted = TransportEnv(EnvConfig(num_envs=4, history=3, episode_seconds=2.0,
                                    critic_payload_tilt=True))
    slices = tilted.critic_slices()
    assert slices["payload_tilt"] == slice(env.critic_slices()["payload_height"].stop,
                                           slices["payload_height"].stop + 1)
    plain, with_tilt = (_run(e, make_policy("admittance", e), 30, seed=3) for e in (env, tilted))
    tilt = tilt_of(tilted.snapshot.payload_quat)
    for a, b in zip(plain[1:], with_tilt[1:]):
        width = a.shape[1] - 1  # policy + critic, the reward last
        np.testing.assert_array_equal(b[:, :width], a[:, :width])
        np.testing.assert_array_equal(b[:, -1], a[:, -1])
    last = with_tilt[-1][:, -2]  # the tilt column sits just before the reward
    np.testing.assert_allclose(last, tilt, atol=1e-6)
    assert last.max() > 0.0


def test_wrench_observation_received_shows_the_grasp_wrench_and_changes_nothing_else(env):
    """With ``wrench_observation: received`` one robot's teacher and critic read the wrench
    through its grasp; the dynamics, o_trans, the reward and the recorded intent are those of
    the default (a policy that ignores the wrench acts the same in both)."""
    from paint_data.sim.kinematics import received_wrench

    felt = TransportEnv(EnvConfig(num_envs=4, history=3, episode_seconds=2.0,
                                  wrench_observation="received"))
    wrench = env.critic_slices()["wrench"]
    plain, received = (_run(e, make_policy("zero", e), 30, seed=3) for e in (env, felt))
    o_trans = plain[0].shape[1]
    for a, b in zip(plain[1:], received[1:]):
        np.testing.assert_array_equal(b[:, :o_trans], a[:, :o_trans])
        np.testing.assert_array_equal(b[:, -1], a[:, -1])
    critic = received[-1][:, o_trans:-1]
    np.testing.assert_allclose(critic[:, wrench], received_wrench(felt), atol=1e-5)
    assert np.abs(critic[:, wrench] - plain[-1][:, o_trans:-1][:, wrench]).max() > 0.1
    np.testing.assert_array_equal(felt.snapshot.wrench, env.snapshot.wrench)  # the intent
    with pytest.raises(ConfigError, match="'felt'"):
        EnvConfig(wrench_observation="felt")


def test_wrench_lowpass_filters_only_the_policys_wrench_and_starts_each_episode_at_it(env):
    """With ``wrench_lowpass_s`` the ``wrench`` group is the first-order low-pass of the
    critic's (unfiltered) wrench plus the same noise; o_trans, the critic, the reward and
    the recorded wrench are the default's, and an episode that starts anew (2 s episodes,
    auto-reset) starts its filter at its first wrench. ``wrench_lowpass_order: 2`` is two such
    stages in series."""
    tau, dt = 0.3, env.dt
    filtered_env = TransportEnv(EnvConfig(num_envs=4, history=3, episode_seconds=2.0,
                                          wrench_lowpass_s=tau))
    second_order_env = TransportEnv(EnvConfig(num_envs=4, history=3, episode_seconds=2.0,
                                              wrench_lowpass_s=tau, wrench_lowpass_order=2))
    wrench = env.critic_slices()["wrench"]
    zero = make_policy("zero", env)
    plain_obs, filtered_obs = env.reset(seed=3), filtered_env.reset(seed=3)
    second_obs = second_order_env.reset(seed=3)
    np.testing.assert_array_equal(filtered_obs["wrench"], plain_obs["wrench"])
    np.testing.assert_array_equal(second_obs["wrench"], plain_obs["wrench"])
    state = plain_obs["critic"][:, wrench].astype(np.float64)
    second_state = state.copy()
    lag, second_lag = [], []
    for step in range(1, 131):  # past the first episode's 100 steps
        plain_obs, plain_reward, *_ = env.step(zero.act(plain_obs))
        filtered_obs, filtered_reward, *_ = filtered_env.step(zero.act(filtered_obs))
        second_obs = second_order_env.step(zero.act(second_obs))[0]
        for key in ("policy", "critic"):
            np.testing.assert_array_equal(filtered_obs[key], plain_obs[key])
        np.testing.assert_array_equal(filtered_reward, plain_reward)
        raw = plain_obs["critic"][:, wrench].astype(np.float64)
        gain = dt / (tau + dt)
        second_state = (raw if step == 100 else
                        second_state + gain * (state + gain * (raw - state) - second_state))
        state = raw if step == 100 else state + gain * (raw - state)
        noise = plain_obs["wrench"] - raw
        np.testing.assert_allclose(filtered_obs["wrench"], state + noise, atol=1e-3)
        np.testing.assert_allclose(second_obs["wrench"], second_state + noise, atol=1e-3)
        lag.append(np.abs(state - raw).max())
        second_lag.append(np.abs(second_state - raw).max())
    assert max(lag) > 1.0 and lag[99] == 0.0  # it lags, and the new episode starts level
    assert max(second_lag) > max(lag) and second_lag[99] == 0.0
    np.testing.assert_array_equal(filtered_env.snapshot.wrench, env.snapshot.wrench)
    with pytest.raises(ConfigError, match="wrench_lowpass_s"):
        EnvConfig(wrench_lowpass_s=-0.1)
    with pytest.raises(ConfigError, match="wrench_lowpass_order"):
        EnvConfig(wrench_lowpass_order=0)


def test_a_lowpass_range_draws_each_episodes_time_constant_and_leaves_the_episode_alone(env):
    """``wrench_lowpass_range_s``: every episode's robots share one time constant drawn from
    the range (a new one after an auto-reset), the wrench group is filtered with it, and
    everything else of the first episodes is what it is without the range (later ones draw
    on from the same generators)."""
    ranged = TransportEnv(EnvConfig(num_envs=4, history=3, episode_seconds=2.0,
                                    wrench_lowpass_range_s=(0.2, 1.0)))
    wrench = env.critic_slices()["wrench"]
    zero = make_policy("zero", env)
    plain_obs, ranged_obs = env.reset(seed=3), ranged.reset(seed=3)
    taus = [ranged.state.wrench_filter.time_constant_s.copy()]
    assert ((taus[0] >= 0.2) & (taus[0] <= 1.0)).all() and len(set(taus[0])) == 4
    state = plain_obs["critic"][:, wrench].astype(np.float64)
    for step in range(1, 101):
        plain_obs = env.step(zero.act(plain_obs))[0]
        ranged_obs = ranged.step(zero.act(ranged_obs))[0]
        if step == 100:  # the auto-reset drew new ones
            taus.append(ranged.state.wrench_filter.time_constant_s.copy())
            assert not np.allclose(taus[0], taus[1])
            np.testing.assert_allclose(ranged_obs["wrench"], ranged.state.wrench_filter.shown
                                       + ranged_obs["wrench"] - ranged_obs["critic"][:, wrench],
                                       atol=1e-3)
            np.testing.assert_allclose(ranged.state.wrench_filter.shown,
                                       ranged_obs["critic"][:, wrench], atol=1e-4)
            break
        for key in ("policy", "critic"):
            np.testing.assert_array_equal(ranged_obs[key], plain_obs[key])
        raw = plain_obs["critic"][:, wrench].astype(np.float64)
        gain = (env.dt / (taus[-1] + env.dt))[:, None]
        state = state + gain * (raw - state)
        np.testing.assert_allclose(ranged_obs["wrench"], state + plain_obs["wrench"] - raw,
                                   atol=1e-3)
    assert len(taus) == 2
    for bad, needle in (((1.0, 0.5), "wrench_lowpass_range_s"), ((0.1,), "wrench_lowpass_range_s"),
                        ((-1.0, 0.5), "wrench_lowpass_range_s")):
        with pytest.raises(ConfigError, match=needle):
            EnvConfig(wrench_lowpass_range_s=bad)
    with pytest.raises(ConfigError, match="oscillation_lowpass_s"):
        EnvConfig(oscillation_lowpass_s=-1.0)
    with pytest.raises(ConfigError, match="oscillation_threshold_n"):
        EnvConfig(oscillation_threshold_n=0.0)


def test_latched_episodes_start_latched_and_show_their_own_wrench(env):
    """``latch_probability``: some episodes start with their latch tripped (``wrench_latched``
    1 from the reset), their wrench is ``latched_wrench_observation``'s (the wrench through
    the grasp) through the latched low-pass, and the open ones keep the intent, unfiltered;
    everything but those groups is the episode without the latch."""
    latched_env = TransportEnv(EnvConfig(num_envs=8, history=3, episode_seconds=2.0,
                                         oscillation_lowpass_s=1.0, latch_probability=0.5,
                                         latched_wrench_observation="received"))
    received_env = TransportEnv(EnvConfig(num_envs=8, history=3, episode_seconds=2.0,
                                          wrench_observation="received"))
    plain_env = TransportEnv(EnvConfig(num_envs=8, history=3, episode_seconds=2.0))
    zero = make_policy("zero", env)
    obs = [e.reset(seed=5) for e in (latched_env, received_env, plain_env)]
    latched = obs[0]["wrench_latched"][:, 0] > 0.5
    assert 0 < latched.sum() < 8
    wrench = env.critic_slices()["wrench"]
    gain = env.dt / (1.0 + env.dt)
    state = obs[1]["critic"][:, wrench].astype(np.float64)
    for _ in range(20):
        obs = [e.step(zero.act(o))[0] for e, o in zip((latched_env, received_env, plain_env),
                                                       obs)]
        np.testing.assert_array_equal(obs[0]["policy"], obs[2]["policy"])
        np.testing.assert_array_equal(obs[0]["wrench_latched"][:, 0] > 0.5, latched)
        received, intent = (o["critic"][:, wrench].astype(np.float64) for o in obs[1:])
        critic = obs[0]["critic"][:, wrench]
        np.testing.assert_allclose(critic[latched], received[latched], atol=1e-4)
        np.testing.assert_allclose(critic[~latched], intent[~latched], atol=1e-4)
        state = state + gain * (received - state)
        noise = obs[2]["wrench"] - intent  # the same draws in every environment
        np.testing.assert_allclose(obs[0]["wrench"][latched], (state + noise)[latched],
                                   atol=1e-3)
        np.testing.assert_allclose(obs[0]["wrench"][~latched], obs[2]["wrench"][~latched],
                                   atol=1e-4)
    with pytest.raises(ConfigError, match="oscillation_lowpass_s"):
        EnvConfig(latch_probability=0.5)
    with pytest.raises(ConfigError, match="latched_wrench_observation"):
        EnvConfig(latched_wrench_observation="leader")


def test_same_seed_repeats_exactly_and_other_seeds_differ(env):
    policy = make_policy("admittance", env)
    first = _run(env, policy, 40, seed=5)
    second = _run(env, policy, 40, seed=5)
    for a, b in zip(first, second):
        np.testing.assert_array_equal(a, b)
    other = _run(env, policy, 40, seed=6)
    assert not np.array_equal(first[-1], other[-1])
    assert not np.array_equal(first[0], other[0])  # noise and mass differ from the start


def test_admittance_follows_a_30_newton_push_carrying_4_kg():
    env = TransportEnv(EnvConfig(
        num_envs=2, episode_seconds=10.0, auto_reset=False, mass_range_kg=None,
        payload=PayloadConfig(mass_kg=4.0),
        profile=ProfileConfig(zero_probability=0.0)))
    policy = make_policy("admittance", env)
    obs = env.reset(seed=0)
    env.state.plan.targets[:] = 0.0
    env.state.plan.targets[:, 0, 0] = 30.0  # constant forward push on the plateau
    speeds = []
    for step in range(int(8.0 / env.dt)):
        obs, _, terminated, _, info = env.step(policy.act(obs))
        assert not terminated.any()
        if step * env.dt >= 3.0:
            assert np.allclose(info["wrench"][:, 0], 30.0)
            speeds.append(env.snapshot.base_twist[:, 0, 0])
    speed = np.mean(speeds, axis=0)
    assert np.all(np.abs(speed - 0.75) <= 0.15 * 0.75), speed


def test_a_fallen_robot_terminates_with_reason_fall_and_auto_resets():
    env = TransportEnv(EnvConfig(num_envs=2, episode_seconds=2.0))
    env.reset(seed=0)
    # fault injection through MuJoCo's batch bindings (the env's state API is read-only)
    qpos = env.batch.bind("qpos")
    qpos[0, env.model.joint("r0/base").qposadr[0] + 2] = 0.15  # base dropped near the ground
    env.batch.forward()
    _, reward, terminated, truncated, info = env.step(np.zeros((2, 9)))
    assert terminated.tolist() == [True, False] and not truncated.any()
    assert TERMINATION_REASONS[info["termination_reason"][0]] == "fall"
    assert info["reward_terms"]["termination"][0] == pytest.approx(-50.0)
    assert env.state.step[0] == 0 and env.state.step[1] == 1  # env 0 started over
    assert env.snapshot.base_pos[0, 0, 2] == pytest.approx(spot.STANDING_HEIGHT)


def test_blow_up_is_caught_and_reported_as_unstable():
    env = TransportEnv(EnvConfig(num_envs=2, episode_seconds=2.0, auto_reset=False))
    env.reset(seed=0)
    env.batch.bind("qvel")[1, :] = np.nan
    _, reward, terminated, _, info = env.step(np.zeros((2, 9)))
    assert terminated.tolist() == [False, True]
    assert TERMINATION_REASONS[info["termination_reason"][1]] == "unstable"
    assert np.all(np.isfinite(reward))


def test_payload_drop_terminates():
    env = TransportEnv(EnvConfig(num_envs=1, episode_seconds=2.0, auto_reset=False))
    env.reset(seed=0)
    tilt = np.deg2rad(60)  # payload pitched far beyond the 45 degree limit
    adr = env.model.joint("payload").qposadr[0]
    env.batch.bind("qpos")[0, adr + 3:adr + 7] = [np.cos(tilt / 2), 0, np.sin(tilt / 2), 0]
    env.batch.forward()
    _, _, terminated, _, info = env.step(np.zeros((1, 9)))
    assert TERMINATION_REASONS[info["termination_reason"][0]] in ("payload_drop", "unstable")
    assert terminated[0]


def test_episodes_time_out_at_episode_seconds():
    env = TransportEnv(EnvConfig(num_envs=1, episode_seconds=0.2, auto_reset=False))
    env.reset(seed=1)
    for _ in range(10):
        _, _, terminated, truncated, info = env.step(np.zeros((1, 9)))
    assert truncated[0] and not terminated[0]
    assert TERMINATION_REASONS[info["termination_reason"][0]] == "timeout"


@pytest.mark.parametrize("name", sorted(POLICIES))
def test_every_registered_policy_acts_in_range(env, name):
    policy = make_policy(name, env)
    obs = env.reset(seed=2)
    for _ in range(5):
        action = policy.act(obs)
        assert action.shape == (4, 9) and np.all(np.abs(action) <= 1.0)
        obs, *_ = env.step(action)


def test_damped_arm_does_not_read_the_wrench(env):
    policy = make_policy("damped-arm", env)
    obs = env.reset(seed=3)
    a = policy.act(obs)
    policy.reset(np.arange(4))
    obs["wrench"] = obs["wrench"] + 100.0
    np.testing.assert_array_equal(policy.act(obs), a)


def test_config_rejects_bad_history_and_mass_range():
    with pytest.raises(ConfigError,
                       match="history H must be a whole number of frames from 1 to 500, got 0"):
        EnvConfig(history=0)
    with pytest.raises(ConfigError, match="mass range"):
        EnvConfig(mass_range_kg=(5.0, 1.0))


def test_payload_tilt_reward_is_the_payloads_tilt_after_the_step():
    rewards = RewardConfig(payload_tilt=-2.0)
    env = TransportEnv(EnvConfig(num_envs=2, episode_seconds=2.0, rewards=rewards))
    env.reset(seed=0)
    action = np.zeros((2, 9))
    action[1, 3:] = 0.8  # env 1 swings its arm: the payload tilts
    for _ in range(25):
        _, _, _, _, info = env.step(action)
    tilt_rad = np.radians(env.snapshot.payload_tilt_deg)
    assert tilt_rad[1] > tilt_rad[0] + 0.02
    np.testing.assert_allclose(info["reward_terms"]["payload_tilt"], -2.0 * env.dt * tilt_rad,
                               rtol=1e-9)
