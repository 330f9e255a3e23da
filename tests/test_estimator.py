"""Intent estimators: learned on real parquet datasets, the analytic one on real physics."""

import json

import numpy as np
import pytest
from cli_run import one_error_line as _one_error_line
from cli_run import run

from paint_data.bench import _synthetic_episodes
from paint_data.collect.recorder import observation_frame
from paint_data.datasets.schema import DEFAULT_COLUMNS, features
from paint_data.datasets.writer import DatasetWriter
from paint_data.errors import PaintDataError
from paint_data.estimators.analytic_estimator import AnalyticEstimator
from paint_data.eval.estimation import estimation_report
from paint_data.formats.estimator_file import load_estimator
from paint_data.models.estimator_data import EstimatorData, phase_masks
from paint_data.models.train_estimator import EstimatorTrainConfig, train_estimator
from paint_data.sim import spot_constants as spot
from paint_data.sim.env import EnvConfig, NoiseConfig, TransportEnv
from paint_data.sim.scene import build_scene

RNG = np.random.default_rng(7)
W_NOW, W_PAST = RNG.normal(size=(18, 3)), RNG.normal(size=(18, 3))


def known_wrench(state: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
    """Fx, Fy, tau_z from the current and the 3-frames-old state (clamped at the start)."""
    past = state[np.maximum(np.arange(len(state)) - 3, episode_start)]
    linear = state @ W_NOW + past @ W_PAST
    return np.column_stack([20 * np.tanh(linear[:, 0] / 8), 20 * np.tanh(linear[:, 1] / 8),
                            5 * np.tanh(linear[:, 2] / 8)])


def write_synthetic(path, n_episodes=80, length=150, drop=None):
    episodes = _synthetic_episodes(n_episodes, length, seed=3)
    for k, episode in enumerate(episodes):
        state = episode.frames["observation.state"]
        episode.frames["observation.privileged.wrench"] = known_wrench(
            state, np.zeros(length, int)).astype(np.float32)
        episode.frames["observation.privileged.payload_mass"] = np.full(length, 2.0 + k % 7,
                                                                        np.float32)
        if drop:
            episode.frames.pop(drop)
    specs = {k: v for k, v in features().items() if k != drop}
    writer = DatasetWriter.create(path, specs, {"synthetic": True})
    writer.commit(episodes)
    return path


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    return write_synthetic(tmp_path_factory.mktemp("est") / "synthetic")


def test_mlp_learns_a_known_relation_to_near_zero_error_and_beats_ridge(synthetic, tmp_path):
    common = dict(dataset=str(synthetic), history=4, seed=0, threads=1)
    mlp = train_estimator(EstimatorTrainConfig(out=str(tmp_path / "mlp"), kind="mlp",
                                               epochs=150, patience=150, **common), command="t")
    ridge = train_estimator(EstimatorTrainConfig(out=str(tmp_path / "ridge"), kind="ridge",
                                                 **common), command="t")
    data = EstimatorData(synthetic, 4)
    scale = np.abs(data.wrench).mean(axis=0)  # ~9 N and ~2 N·m
    test = mlp["test"]
    assert test["force_mae_n"] < 0.05 * scale[:2].mean(), test
    assert test["torque_mae_nm"] < 0.05 * scale[2], test
    assert test["force_mae_n"] < 0.3 * ridge["test"]["force_mae_n"]
    curve = mlp["training"]["curve"]
    assert curve[-1]["train_loss"] < 0.05 * curve[0]["train_loss"]  # the loss fell
    # The exported file reproduces the network and carries its spec.
    estimator = load_estimator(tmp_path / "mlp" / "estimator.onnx")
    assert estimator.spec.history == 4 and estimator.spec.kind == "mlp"
    frames = np.arange(0, len(data), 97)
    windows = data.windows(frames)
    from_file = estimator.predict({"observation.state": windows})
    assert np.abs(from_file - data.wrench[frames]).mean() < 0.1 * scale.mean()
    metrics = json.loads((tmp_path / "mlp" / "metrics.json").read_text())
    assert metrics["dataset"]["split_episodes"] == {"test": 8, "val": 8, "train": 64}
    assert (tmp_path / "mlp" / "loss.png").stat().st_size > 1000


def test_splits_are_by_episode(synthetic):
    data = EstimatorData(synthetic, 2)
    splits = data.split(0.1, 0.1, seed=1)
    sets = {k: set(np.unique(data.episode_index[v])) for k, v in splits.items()}
    assert not (sets["train"] & sets["test"]) and not (sets["train"] & sets["val"])
    assert sum(len(v) for v in splits.values()) == len(data)


def test_phases_and_mass_bins():
    wrench = np.zeros((100, 3))
    wrench[10:20, 0] = np.linspace(0, 10, 10)  # ramp
    wrench[20:80, 0] = 10.0  # hold
    episode = np.zeros(100, int)
    phases = phase_masks(wrench, episode, dt=0.02, settle_s=0.1)
    assert phases["ramp"][11:20].all() and not phases["ramp"][21:80].any() and phases["ramp"][80]
    assert phases["hold"][25:80].all() and not phases["hold"][:24].any()
    pred = wrench + np.array([1.0, -1.0, 0.5])
    mass = np.where(np.arange(100) < 50, 2.2, 7.5)
    report = estimation_report(pred, wrench, mass, phases)
    assert report["force_mae_n"] == pytest.approx(1.0)
    assert report["torque_mae_nm"] == pytest.approx(0.5)
    assert report["per_mass"]["2"]["frames"] == 50 and report["per_mass"]["4"]["frames"] == 0


def _standing_frames(env, targets, steps):
    obs = env.reset(seed=0)
    env.state.plan.targets[:] = targets[:, None, :]
    frames = []
    for _ in range(steps):
        before = observation_frame(env.snapshot, obs)
        frames.append({k: before[k].copy() for k in
                       ("observation.state", "observation.base.pose")})
        obs, *_ = env.step(np.zeros((env.n, 9)))
    return frames


def _window(frames, end, history):
    return {k: np.stack([frames[s][k] for s in range(end - history + 1, end + 1)], axis=1)
            for k in ("observation.state", "observation.base.pose")}


def test_analytic_estimator_recovers_a_constant_wrench_on_a_standing_robot():
    """Eq. 3-4 with MuJoCo's model: exact up to what the model leaves out (joint friction)."""
    targets = np.array([[20.0, 0.0, 0.0], [0.0, 15.0, 0.0], [0.0, 0.0, 5.0],
                        [-15.0, 10.0, -4.0]])
    config = EnvConfig(num_envs=4, episode_seconds=10.0, mass_range_kg=None,
                       noise=NoiseConfig(0, 0, 0, 0), auto_reset=False,
                       initial_yaw_range_rad=0.0)
    scene = build_scene(config.payload, config.terrain)
    arm_dofs = [scene.model.joint(f"r0/{j}").dofadr[0] for j in spot.ARM_JOINTS]
    friction = scene.model.dof_frictionloss[arm_dofs].copy()
    scene.model.dof_frictionloss[arm_dofs] = 0.0  # Eq. 3 has no joint friction term
    frames = _standing_frames(TransportEnv(config, scene=scene), targets, 200)
    estimate = AnalyticEstimator(history=8).predict(_window(frames, 199, 8))
    assert np.abs(estimate - targets).max() < 0.5, estimate - targets

    # With the model's 0.5 N·m static friction per joint the error stays within what that
    # friction can hold at the hand (well under 2 N here), and the H = 1 static estimate too.
    scene.model.dof_frictionloss[arm_dofs] = friction
    frames = _standing_frames(TransportEnv(config, scene=scene), targets, 200)
    for history in (1, 8):
        estimate = AnalyticEstimator(history=history).predict(
            _window(frames, 199, history))
        assert np.abs(estimate[:, :2] - targets[:, :2]).max() < 2.0
        assert np.abs(estimate[:, 2] - targets[:, 2]).max() < 0.5


def test_heavier_model_links_shift_the_analytic_estimate():
    config = EnvConfig(num_envs=1, episode_seconds=4.0, mass_range_kg=None,
                       noise=NoiseConfig(0, 0, 0, 0), auto_reset=False)
    frames = _standing_frames(TransportEnv(config), np.array([[10.0, 0.0, 0.0]]), 100)
    window = _window(frames, 99, 4)
    exact = AnalyticEstimator(history=4).predict(window)
    heavy = AnalyticEstimator(history=4, link_mass_scale=1.1).predict(window)
    assert np.abs(heavy - exact).max() > 0.3  # gravity of the arm is misattributed


def test_train_estimator_bad_inputs_are_one_line_exit_2(synthetic, tmp_path):
    out = str(tmp_path / "o")
    _one_error_line(run("train-estimator", "--dataset", str(tmp_path / "missing"), "--out", out),
                    "missing", "does not exist")
    no_wrench = write_synthetic(tmp_path / "nowrench", n_episodes=4, length=20,
                                drop="observation.privileged.wrench")
    _one_error_line(run("train-estimator", "--dataset", str(no_wrench), "--out", out),
                    "observation.privileged.wrench")
    _one_error_line(run("train-estimator", "--dataset", str(synthetic), "--out", out,
                        "--history", "500"), "H=500", "150 frames")
    _one_error_line(run("train-estimator", "--dataset", str(synthetic), "--out", out,
                        "--kind", "lstm"), "'lstm'")
    _one_error_line(run("eval", "--estimator", str(tmp_path / "none.onnx")), "none.onnx")


def test_train_estimator_json_reports_test_metrics_per_mass(synthetic, tmp_path):
    result = run("train-estimator", "--dataset", str(synthetic), "--out",
                 str(tmp_path / "r"), "--kind", "ridge", "--history", "2", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["history"] == 2
    assert set(report["test"]["per_mass"]) == {"2", "4", "8"}
    # The reported errors are the written file's errors on the test episodes, recomputed
    # here from the split train-estimator documents (by episode, defaults, seed 0).
    data = EstimatorData(synthetic, 2)
    splits = data.split(0.1, 0.1, seed=0)
    test, true = splits["test"], data.wrench[splits["test"]]
    pred = load_estimator(tmp_path / "r" / "estimator.onnx").predict(
        {"observation.state": data.windows(test)})
    error = np.abs(pred - true)
    written = json.loads((tmp_path / "r" / "metrics.json").read_text())["test"]
    assert written["frames"] == len(test) == 8 * 150
    assert written["force_mae_n"] == report["test"]["force_mae_n"]
    assert report["test"]["force_mae_n"] == pytest.approx(error[:, :2].mean(), rel=1e-5)
    assert report["test"]["torque_mae_nm"] == pytest.approx(error[:, 2].mean(), rel=1e-5)
    mass = data.mass_kg[test]
    for centre in (2, 4, 8):
        rows = np.abs(mass - centre) <= 1.0
        row = report["test"]["per_mass"][str(centre)]
        assert written["per_mass"][str(centre)]["frames"] == rows.sum() > 0
        assert row["force_mae_n"] == pytest.approx(error[rows, :2].mean(), rel=1e-5)
    # and they are well below predicting the training mean (ridge sees the current frame of
    # the known relation; it cannot see the 3-frames-old one: about 0.7 of the mean's error)
    mean = data.wrench[splits["train"]].mean(axis=0)
    assert report["test"]["force_mae_n"] < 0.8 * np.abs(true[:, :2] - mean[:2]).mean()
    assert report["test"]["torque_mae_nm"] < 0.8 * np.abs(true[:, 2] - mean[2]).mean()
    assert (tmp_path / "r" / "summary.md").read_text().count("|") > 20


def test_missing_columns_name_the_feature(tmp_path):
    path = write_synthetic(tmp_path / "nopose", n_episodes=4, length=20,
                           drop="observation.base.pose")
    with pytest.raises(PaintDataError, match="observation.base.pose"):
        EstimatorData(path, 2, extra_keys=("observation.base.pose",))
    assert set(DEFAULT_COLUMNS) <= set(features())


# `small_estimator` (ridge, H = 2, on a short real collection) is in conftest.py.


def test_collect_with_estimator_records_what_the_file_predicts(small_estimator, tmp_path):
    """The recorded estimate is the estimator on the recorded o_trans windows, and MCAP has it."""
    from mcap.reader import make_reader

    from paint_data.collect.run import CollectConfig, collect
    from paint_data.datasets.loader import HistoryWindows

    out = tmp_path / "with_est"
    collect(CollectConfig(out=str(out), policy="admittance", episodes=2, batch_size=2,
                          env=EnvConfig(episode_seconds=1.0), estimator=str(small_estimator)))
    windows = HistoryWindows(out, 2, ["observation.state", "observation.estimated.wrench"])
    expected = load_estimator(small_estimator).predict(
        {"observation.state": windows.window("observation.state")})
    recorded = windows.column("observation.estimated.wrench")
    np.testing.assert_allclose(recorded, expected, atol=1e-3)
    log = sorted(out.rglob("*.mcap"))[0]
    with log.open("rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert "/wrench/estimated" in topics


def test_eval_with_estimator_reports_online_estimation_errors(small_estimator):
    result = run("eval", "--policy", "admittance", "--estimator", str(small_estimator),
                 "--masses", "2", "--episodes", "2", "--episode-seconds", "1", "--json")
    assert result.returncode == 0, result.stderr
    metrics = json.loads(result.stdout)["per_mass"]["2"]
    assert 0 < metrics["force_est_error"] < 40 and 0 < metrics["torque_est_error"] < 10
    assert "+estimator:" in json.loads(result.stdout)["policy"]
    too_long = run("eval", "--estimator", str(small_estimator), "--history", "1")
    _one_error_line(too_long, "H=2", "--history 2")


def test_the_received_target_is_the_grasp_wrench_beside_the_intent(teacher_data, tmp_path):
    intent = EstimatorData(teacher_data, 2)
    received = EstimatorData(teacher_data, 2, target="received")
    assert received.target == "received" and received.wrench.shape == intent.wrench.shape
    # One robot's grasp passes the partner's push on, with the payload's dynamics between.
    for k in range(2):
        assert np.corrcoef(received.wrench[:, k], intent.wrench[:, k])[0, 1] > 0.5
    assert np.abs(received.wrench - intent.wrench).mean() > 0.1
    result = train_estimator(EstimatorTrainConfig(dataset=str(teacher_data), history=2,
                                                  kind="ridge", target="received",
                                                  out=str(tmp_path / "r")), command="t")
    assert np.isfinite(result["test"]["force_mae_n"])
    with pytest.raises(PaintDataError, match="'grip'"):
        EstimatorTrainConfig(dataset=str(teacher_data), target="grip")
