"""The analytic estimator in the loop (``--estimator analytic[:H]``) and the wrench low-pass on
an estimate that drives a policy."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from cli_run import run
from small_data import collect_small, read_data

from paint_data.errors import ConfigError
from paint_data.estimators.analytic_estimator import AnalyticEstimator
from paint_data.lowpass import lowpass_gain
from paint_data.policies.analytic import DEFAULT_ANALYTIC_HISTORY, analytic_history
from paint_data.policies.estimated import with_estimator
from paint_data.sim.env import EnvConfig, TransportEnv

TEACHER = Path(__file__).resolve().parents[1] / "artifacts" / "teacher" / "teacher.onnx"
ESTIMATOR = TEACHER.parents[1] / "estimator" / "estimator.onnx"


def test_analytic_estimator_values_parse_or_are_refused():
    assert analytic_history("analytic") == DEFAULT_ANALYTIC_HISTORY
    assert analytic_history("analytic:6") == 6
    assert analytic_history("runs/estimator.onnx") is None
    for bad, needle in (("analytic:x", "whole number"), ("analytic:1", "H >= 2"),
                        ("analytic:999", "analytic:H")):
        with pytest.raises(ConfigError, match=needle):
            analytic_history(bad)


def test_the_online_analytic_estimate_is_the_offline_model_on_the_recorded_frames(tmp_path):
    """collect records the estimate of each step; the offline estimator on the same dataset
    windows (state and base pose) gives the same numbers once a window holds no padding."""
    path = tmp_path / "d"
    collect_small(path, policy=f"teacher:{TEACHER}", episodes=2, estimator="analytic:4",
                  estimator_mode="observe", formats=("lerobot",))
    data = read_data(path)
    recorded = data["observation.estimated.wrench"]
    episode = data["episode_index"]
    state, pose = data["observation.state"], data["observation.base.pose"]
    model, h = AnalyticEstimator(history=4), 4
    checked = 0
    for e in np.unique(episode):
        rows = np.flatnonzero(episode == e)
        for t in range(h - 1, len(rows)):
            window = rows[t - h + 1:t + 1]
            offline = model.predict({"observation.state": state[window][None],
                                     "observation.base.pose": pose[window][None]})
            np.testing.assert_allclose(recorded[rows[t]], offline[0], atol=1e-3)
            checked += 1
    assert checked > 50 and np.abs(recorded).max() > 1.0  # the partner's pull is seen


class _Recorder:
    """A policy that records the wrench it is shown."""

    name, uses_privileged = "recorder", True

    def __init__(self):
        self.seen = []

    def reset(self, env_ids):
        pass

    def act(self, obs):
        self.seen.append(obs["wrench"].astype(np.float64).copy())
        return np.zeros((obs["policy"].shape[0], 9))


def test_a_driving_estimate_goes_through_the_environments_wrench_low_pass():
    env = TransportEnv(EnvConfig(num_envs=2, episode_seconds=1.0, wrench_lowpass_s=0.5))
    recorder = _Recorder()
    policy = with_estimator(recorder, "analytic:4", env)
    obs = env.reset(seed=0)
    policy.reset(np.arange(2))
    estimates = []
    for step in range(6):
        if step == 3:
            policy.reset(np.array([1]))  # row 1 starts a new episode: its filter restarts
        obs = env.step(policy.act(obs))[0]
        estimates.append(policy.last_estimate.copy())
    gain = lowpass_gain(0.5, env.dt)
    expected = estimates[0].copy()
    np.testing.assert_allclose(recorder.seen[0], expected, rtol=1e-5, atol=1e-4)
    for step in range(1, 6):
        expected = expected + gain * (estimates[step] - expected)
        if step == 3:
            expected[1] = estimates[step][1]
        np.testing.assert_allclose(recorder.seen[step], expected, rtol=1e-5, atol=1e-4)
    assert np.abs(recorder.seen[5] - estimates[5]).max() > 1e-3  # it is filtered
    # two stages in series (wrench_lowpass_order: 2)
    env = TransportEnv(EnvConfig(num_envs=2, episode_seconds=1.0, wrench_lowpass_s=0.5,
                                 wrench_lowpass_order=2))
    recorder = _Recorder()
    policy = with_estimator(recorder, "analytic:4", env)
    obs = env.reset(seed=0)
    policy.reset(np.arange(2))
    first = second = None
    for step in range(5):
        obs = env.step(policy.act(obs))[0]
        estimate = policy.last_estimate.astype(np.float64)
        if first is None:
            first, second = estimate.copy(), estimate.copy()
        else:
            first = first + gain * (estimate - first)
            second = second + gain * (first - second)
        np.testing.assert_allclose(recorder.seen[step], second, rtol=1e-5, atol=1e-4)
    assert np.abs(second - first).max() > 1e-3  # the second stage lags the first
    # without the low-pass the policy sees the estimate itself
    env = TransportEnv(EnvConfig(num_envs=2, episode_seconds=1.0))
    recorder = _Recorder()
    policy = with_estimator(recorder, "analytic:4", env)
    obs = env.reset(seed=0)
    for _ in range(3):
        obs = env.step(policy.act(obs))[0]
        np.testing.assert_allclose(recorder.seen[-1], policy.last_estimate, rtol=1e-5,
                                   atol=1e-4)


def test_the_oscillation_latch_slows_a_team_robot_and_leaves_one_robot_fast():
    """The shipped teacher on the analytic estimate with the latch (``oscillation_lowpass_s``):
    both robots of a team on the long box latch within a second; one robot carrying the short
    box does not, and sees what it would see without the latch."""
    from paint_data.policies import make_policy
    from paint_data.policies.team import team_policy

    def run_latch(robots: int, payload: str, latch: float):
        base = EnvConfig()
        env = TransportEnv(EnvConfig(num_envs=2, episode_seconds=1.0, robots=robots,
                                     payload=replace(base.payload, preset=payload,
                                                     mass_kg=12.0 if robots > 1 else 4.0),
                                     mass_range_kg=None, wrench_lowpass_s=0.25,
                                     oscillation_lowpass_s=latch, auto_reset=False))
        policy = with_estimator(team_policy([f"teacher:{TEACHER}"], env, make_policy),
                                "analytic:4", env)
        obs = env.reset(seed=0)
        policy.reset(np.arange(2))
        actions = []
        for _ in range(env.config.max_steps):
            actions.append(policy.act(obs))
            obs = env.step(actions[-1])[0]
        return policy.latched, np.array(actions)

    latched, _ = run_latch(2, "long", 1.0)
    assert latched.shape == (4,) and latched.all()
    latched, actions = run_latch(1, "short", 1.0)
    assert not latched.any()
    np.testing.assert_array_equal(actions, run_latch(1, "short", 0.0)[1])


def test_eval_runs_the_teacher_on_the_analytic_estimate_and_refuses_bad_values(tmp_path):
    done = run("eval", "--policy", f"teacher:{TEACHER}", "--estimator", "analytic",
               "--episodes", "1", "--masses", "2", "--episode-seconds", "1",
               "--out", str(tmp_path / "e"))
    assert done.returncode == 0, done.stderr[-2000:]
    import json

    metrics = json.loads((tmp_path / "e" / "metrics.json").read_text())
    assert "analytic:4" in metrics["policy"]
    assert np.isfinite(metrics["per_mass"]["2"]["force_est_error"])
    for value, needle in (("analytic:x", "whole number"), ("analytic:16", "history")):
        bad = run("eval", "--policy", f"teacher:{TEACHER}", "--estimator", value,
                  "--episodes", "1")
        assert bad.returncode == 2 and needle in bad.stderr, bad.stderr[-2000:]
        assert "Traceback" not in bad.stderr
    legs = run("eval", "--policy", "admittance", "--estimator", "analytic",
               "--embodiment", "legs", "--episodes", "1")
    assert legs.returncode == 2 and "models the arm" in legs.stderr, legs.stderr[-2000:]


def test_a_latched_estimator_drives_the_latched_rows_and_is_what_the_latch_watches():
    """``with_estimator(..., latched_estimator_path=)``: the learned estimator drives an open
    robot; in a team the latch watches the analytic estimate, and a latched robot is driven
    by it (``last_estimate``) through the slow filter."""
    from paint_data.policies import make_policy
    from paint_data.policies.team import team_policy

    base = EnvConfig()
    env = TransportEnv(EnvConfig(num_envs=2, episode_seconds=1.0, robots=2,
                                 payload=replace(base.payload, preset="long", mass_kg=12.0),
                                 mass_range_kg=None, wrench_lowpass_s=0.25,
                                 oscillation_lowpass_s=1.0, auto_reset=False))
    team = team_policy([f"teacher:{TEACHER}"], env, make_policy)
    policy = with_estimator(team, ESTIMATOR, env, latched_estimator_path="analytic:4")
    watcher = with_estimator(_Recorder(), "analytic:4", env, "observe")
    obs = env.reset(seed=0)
    policy.reset(np.arange(2))
    for _ in range(env.config.max_steps):
        watcher.act(obs)
        analytic = watcher.last_estimate
        obs = env.step(policy.act(obs))[0]
        latched = policy.latched
        np.testing.assert_allclose(policy.last_estimate[latched], analytic[latched],
                                   rtol=1e-5, atol=1e-4)
    assert latched.all()
    assert "latched-estimator:analytic:4" in policy.name
    with pytest.raises(ConfigError, match="oscillation_lowpass_s"):
        with_estimator(team, ESTIMATOR, TransportEnv(EnvConfig(num_envs=1, robots=1)),
                       latched_estimator_path="analytic:4")


def test_collect_records_what_the_latched_estimator_drives_and_refuses_it_without_latch(
        tmp_path):
    """``collect --latched-estimator``: a team of two on the long box, the learned estimator
    driving until the latch trips and the analytic one after; the dataset records the
    estimate that drove each frame, and the latched estimator with its run."""
    base = EnvConfig()
    env = replace(base, episode_seconds=1.0, robots=2, mass_range_kg=None,
                  payload=replace(base.payload, preset="long", mass_kg=12.0),
                  wrench_lowpass_s=0.1, oscillation_lowpass_s=1.0)
    path = tmp_path / "d"
    summary = collect_small(path, policy=f"teacher:{TEACHER}", episodes=1, env=env,
                            estimator=str(ESTIMATOR), latched_estimator="analytic:4",
                            formats=("lerobot",))
    assert summary["episodes"] == 1
    import yaml

    written = yaml.safe_load((path / "meta" / "config.yaml").read_text())
    assert written["latched_estimator"] == "analytic:4"  # collect --config reads it back
    assert written["estimator"] == str(ESTIMATOR)
    recorded = read_data(path)["observation.estimated.wrench"]
    assert np.isfinite(recorded).all() and np.abs(recorded).max() > 1.0
    result = run("collect", "--out", str(tmp_path / "x"), "--policy", f"teacher:{TEACHER}",
                 "--estimator", str(ESTIMATOR), "--latched-estimator", "analytic:4",
                 "--episodes", "1")
    assert result.returncode == 2 and "oscillation_lowpass_s" in result.stderr
    assert not (tmp_path / "x").exists()
