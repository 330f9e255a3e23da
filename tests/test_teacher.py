"""PPO teacher in CI time: losses move, checkpoints round-trip, the export matches."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from paint_data.errors import ConfigError
from paint_data.models.teacher import train_teacher
from paint_data.models.teacher_config import TeacherConfig, rsl_train_cfg


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("teacher") / "run"
    config = TeacherConfig(out=str(out), iterations=4, envs=8, bc_steps=30, bc_epochs=10,
                           episode_seconds=2.0, steps_per_env=16, save_interval=2)
    return config, train_teacher(config, command="pytest")


def test_a_few_ppo_iterations_save_a_checkpoint_and_a_policy_file(run):
    config, summary = run
    out = config.out
    assert summary["iterations"] == 4 and summary["env_steps"] == 4 * 16 * 8
    assert summary["bc_loss"] is not None and summary["bc_loss"] < 0.05
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(out)
    events.Reload()
    losses = [e.value for e in events.Scalars("Loss/surrogate")]
    values = [e.value for e in events.Scalars("Loss/value")]
    assert len(losses) == 4 and len(set(np.round(losses, 12))) > 1  # the loss changes
    assert len(set(np.round(values, 12))) > 1
    assert any("/reward/force_tracking" in t for t in events.Tags()["scalars"])
    saved = json.loads((Path(out) / "train_summary.json").read_text())
    assert saved["teacher"].endswith("teacher.onnx") and (Path(out) / "teacher.onnx").exists()


def test_checkpoint_loads_and_the_export_reproduces_its_actions(run):
    from rsl_rl.runners import OnPolicyRunner

    from paint_data.policies.exported import ExportedPolicy
    from paint_data.sim.env import TransportEnv
    from paint_data.sim.vec_env import RslVecEnv

    config, summary = run
    envs = [TransportEnv(c) for c in config.env_configs()]
    runner = OnPolicyRunner(RslVecEnv(envs), rsl_train_cfg(config), log_dir=None, device="cpu")
    checkpoints = sorted(Path(config.out).glob("model_*.pt"),
                         key=lambda p: int(p.stem.split("_")[1]))
    runner.load(str(checkpoints[-1]))
    actor = runner.alg.actor.eval()
    obs = envs[0].reset(seed=3)
    policy = ExportedPolicy(summary["teacher"], envs[0], kind="teacher")
    mean, std = policy.distribution(obs)
    with torch.no_grad():
        td = {k: torch.from_numpy(v) for k, v in obs.items()}
        from tensordict import TensorDict

        expected = actor(TensorDict(td, batch_size=[envs[0].n])).numpy()
    np.testing.assert_allclose(mean, expected, atol=1e-5)
    np.testing.assert_allclose(std[0], actor.distribution.log_std_param.exp().detach().numpy(),
                               rtol=1e-6)


def test_train_teacher_refuses_to_overwrite_or_resume_nothing(run, tmp_path):
    config, _ = run
    with pytest.raises(ConfigError, match="already holds a training run"):
        train_teacher(TeacherConfig(out=config.out, iterations=1, envs=2))
    with pytest.raises(ConfigError, match="nothing to resume"):
        train_teacher(TeacherConfig(out=str(tmp_path / "new"), iterations=1, envs=2,
                                    resume=True))


def test_train_teacher_cli_reads_a_yaml_config(tmp_path):
    import subprocess
    import sys

    config = tmp_path / "teacher.yaml"
    config.write_text("arm_posture_weight: -0.15\nbc_steps: 5\nbc_epochs: 1\n"
                      "episode_seconds: 1.0\nsteps_per_env: 8\n")
    out = tmp_path / "run"
    result = subprocess.run([sys.executable, "-c", "from paint_data.cli import main; main()",
                             "train-teacher", "--out", str(out), "--config", str(config),
                             "--iterations", "1", "--envs", "2", "--json"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    saved = json.loads((out / "teacher_config.json").read_text())
    assert saved["arm_posture_weight"] == -0.15 and saved["iterations"] == 1
    assert saved["envs"] == 2 and saved["learning_rate"] == 3e-4  # defaults fill the rest


ESTIMATOR = Path(__file__).resolve().parent.parent / "artifacts" / "estimator" / "estimator.onnx"


def test_online_estimator_learns_the_states_it_is_shown():
    """Shown a real environment's o_trans with the true wrench, the in-loop estimator updates
    every ``update_every`` steps and ends closer to the truth on those states than the file
    it started from."""
    from paint_data.formats.estimator_file import load_estimator
    from paint_data.models.online_estimator import OnlineEstimator
    from paint_data.sim.env import EnvConfig, TransportEnv
    from paint_data.sim.vec_env import true_wrench

    env = TransportEnv(EnvConfig(num_envs=8, history=8, episode_seconds=3.0))
    online = OnlineEstimator(ESTIMATOR, update_every=5, gradient_steps=20,
                             learning_rate=1e-3, batch_size=256)
    windows, truths = [], []
    obs = env.reset()
    rng = np.random.default_rng(0)
    for _ in range(100):
        obs, *_ = env.step(rng.uniform(-1, 1, (env.n, env.action_dim)))
        online.observe(obs["policy"], true_wrench(obs))
        windows.append(obs["policy"])
        truths.append(true_wrench(obs))
    assert online.updates_ == 20
    windows, truths = np.concatenate(windows), np.concatenate(truths)
    start = np.abs(load_estimator(ESTIMATOR).predict_last(windows) - truths).mean()
    learned = np.abs(online.predict_last(windows) - truths).mean()
    assert learned < 0.8 * start, (start, learned)
    assert np.allclose(true_wrench(env.observe()), env.observe()["critic"][:, 144:147])


def test_force_estimator_baseline_trains_its_estimator_inside_the_ppo_loop(tmp_path):
    """--estimator-online: the trained estimator is written beside the policy, embedded in
    it, and differs from the file it started from."""
    import onnx
    from onnx import numpy_helper

    from paint_data.formats.policy_file import read_spec

    config = TeacherConfig(out=str(tmp_path / "fe"), iterations=2, envs=8, episode_seconds=2.0,
                           steps_per_env=16, estimator=str(ESTIMATOR), estimator_online=True)
    summary = train_teacher(config, command="pytest force est online")
    trained = Path(config.out) / "estimator_online.onnx"
    assert summary["estimator"] == str(trained) and trained.exists()
    assert read_spec(summary["teacher"]).kind == "student"

    def weights(path):
        return {i.name: numpy_helper.to_array(i) for i in onnx.load(str(path)).graph.initializer}

    before, after = weights(ESTIMATOR), weights(trained)
    assert set(before) == set(after)
    assert any(not np.array_equal(before[k], after[k]) for k in before)


def test_estimator_online_needs_an_estimator(tmp_path):
    with pytest.raises(ConfigError, match="--estimator PATH"):
        TeacherConfig(out=str(tmp_path / "x"), estimator_online=True)
