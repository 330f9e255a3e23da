"""PPO teacher in CI time: losses move, checkpoints round-trip, the export matches."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from cli_run import run as run_cli
from cli_run import run_in_process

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


def _train_from_yaml(tmp_path: Path, yaml: str, envs: int) -> dict:
    """``paint-data train-teacher --config`` a file holding ``yaml``, one iteration on ``envs``
    environments, into ``tmp_path/run``; the run's saved config."""
    config = tmp_path / "teacher.yaml"
    config.write_text(yaml)
    result = run_cli("train-teacher", "--out", str(tmp_path / "run"), "--config", str(config),
                     "--iterations", "1", "--envs", str(envs), "--json")
    assert result.returncode == 0, result.stderr[-2000:]
    return json.loads((tmp_path / "run" / "teacher_config.json").read_text())


def test_train_teacher_cli_reads_a_yaml_config(tmp_path):
    saved = _train_from_yaml(tmp_path, "arm_posture_weight: -0.15\nbc_steps: 5\nbc_epochs: 1\n"
                             "episode_seconds: 1.0\nsteps_per_env: 8\n", envs=2)
    assert saved["arm_posture_weight"] == -0.15 and saved["iterations"] == 1
    assert saved["envs"] == 2 and saved["learning_rate"] == 3e-4  # defaults fill the rest


def test_training_mass_range_and_intent_limits_reach_every_environment(tmp_path):
    config = TeacherConfig(out=str(tmp_path / "run"), envs=8, mass_range_kg=[2.0, 12.0],
                           intent_force_max_n=48.0, intent_torque_max_nm=12.0,
                           intent_saturation_probability=0.25, force_tracking_sigma=0.05,
                           torque_tracking_sigma=0.1)
    configs = config.env_configs()
    assert [c.num_envs for c in configs] == [6, 2]  # flat, then rough
    for env in configs:
        assert env.mass_range_kg == (2.0, 12.0)
        assert (env.profile.force_max_n, env.profile.torque_max_nm) == (48.0, 12.0)
        assert env.profile.saturation_probability == 0.25
        assert (env.rewards.sigma_force, env.rewards.sigma_torque) == (0.05, 0.1)
    default = TeacherConfig(out=str(tmp_path / "run")).env_configs()[0]
    assert default.mass_range_kg == (0.0, 10.0) and default.profile.force_max_n == 40.0
    assert (default.rewards.sigma_force, default.rewards.sigma_torque) == (0.25, 0.25)  # paper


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

    from paint_data.formats.policy_file import file_sha256, read_spec
    from paint_data.models.teacher import export_checkpoint
    from paint_data.policies import make_policy
    from paint_data.sim.env import EnvConfig, TransportEnv

    config = TeacherConfig(out=str(tmp_path / "fe"), iterations=2, envs=8, episode_seconds=2.0,
                           steps_per_env=16, estimator=str(ESTIMATOR), estimator_online=True,
                           consolidation_steps=20, consolidation_updates=40)
    summary = train_teacher(config, command="pytest force est online")
    trained = Path(config.out) / "estimator_online.onnx"
    assert summary["estimator"] == str(trained) and trained.exists()
    consolidation = summary["consolidation"]
    assert consolidation["steps"] == 20 and consolidation["gradient_steps"] == 40
    assert consolidation["loss_after"] < consolidation["loss_before"]
    from paint_data.formats.estimator_file import read_estimator_spec

    assert read_estimator_spec(trained).metrics["consolidation_steps"] == 40
    assert read_spec(summary["teacher"]).kind == "student"

    def weights(path):
        return {i.name: numpy_helper.to_array(i) for i in onnx.load(str(path)).graph.initializer}

    before, after = weights(ESTIMATOR), weights(trained)
    assert set(before) == set(after)
    assert any(not np.array_equal(before[k], after[k]) for k in before)
    assert read_spec(summary["teacher"]).metrics["estimator_sha256"] == file_sha256(trained)

    # The same checkpoint with another estimator embedded (Table II's estimator DAgger).
    refit = export_checkpoint(config.out, path=tmp_path / "refit.onnx", estimator=ESTIMATOR)
    assert read_spec(refit).metrics["estimator_sha256"] == file_sha256(ESTIMATOR)
    assert read_spec(refit).kind == "student"
    env = TransportEnv(EnvConfig(num_envs=2, history=8, seed=3))
    obs = env.reset()
    actions = [make_policy(f"student:{path}", env).act(obs)
               for path in (summary["teacher"], refit)]
    assert not np.allclose(actions[0], actions[1])
    with pytest.raises(ConfigError, match="not a paint-data estimator file"):
        export_checkpoint(config.out, path=tmp_path / "bad.onnx",
                          estimator=ESTIMATOR.parent.parent / "teacher" / "teacher.onnx")
    assert not (tmp_path / "bad.onnx").exists()


def test_estimator_online_needs_an_estimator(tmp_path):
    with pytest.raises(ConfigError, match="--estimator PATH"):
        TeacherConfig(out=str(tmp_path / "x"), estimator_online=True)


def _filled_online_estimator(steps: int = 60):
    from paint_data.models.online_estimator import OnlineEstimator
    from paint_data.sim.env import EnvConfig, TransportEnv
    from paint_data.sim.vec_env import true_wrench

    env = TransportEnv(EnvConfig(num_envs=8, history=8, episode_seconds=3.0))
    online = OnlineEstimator(ESTIMATOR, update_every=5, gradient_steps=4, batch_size=256,
                             learning_rate=1e-3)
    online.updating = False
    obs = env.reset()
    rng = np.random.default_rng(1)
    for _ in range(steps):
        obs, *_ = env.step(rng.uniform(-1, 1, (env.n, env.action_dim)))
        online.observe(obs["policy"], true_wrench(obs))
    return online


def test_consolidation_fits_the_buffer_and_leaves_the_step_size_as_it_was():
    """With ``updating`` off the estimator only stores; ``consolidate`` then lowers the Eq. 8
    loss over the whole buffer, counts its steps apart from the in-loop updates and restores
    Adam's step size."""
    online = _filled_online_estimator()
    assert online.updates_ == 0  # stored, not trained
    before = online.buffer_loss()
    loss = online.consolidate(60)
    after = online.buffer_loss()
    assert after < 0.7 * before, (before, after)
    assert np.isfinite(loss) and online.consolidation_steps_ == 60 and online.updates_ == 0
    assert [g["lr"] for g in online._optimiser.param_groups] == [1e-3]
    online.reset_buffer(100)
    assert online.buffer_loss() == 0.0  # empty


SHIPPED_TEACHER = ESTIMATOR.parent.parent / "teacher" / "teacher.onnx"


def test_init_teacher_starts_the_run_exactly_from_the_file(tmp_path):
    """--init-teacher copies the file's normaliser, MLP and action std: with a zero step size
    the exported policy acts exactly like the file it started from."""
    import onnxruntime as ort

    config = TeacherConfig(out=str(tmp_path / "t"), iterations=2, envs=4, episode_seconds=1.0,
                           steps_per_env=8, init_teacher=str(SHIPPED_TEACHER),
                           critic_warmup_iterations=1, learning_rate=0.0)
    summary = train_teacher(config, command="pytest init teacher")
    assert summary["bc_loss"] is None  # no behaviour cloning
    rng = np.random.default_rng(0)
    inputs = {"policy": rng.normal(size=(32, 144)).astype(np.float32),
              "wrench": rng.normal(0, 10, (32, 3)).astype(np.float32)}
    start, end = (ort.InferenceSession(str(p)).run(None, inputs)
                  for p in (SHIPPED_TEACHER, summary["teacher"]))
    np.testing.assert_array_equal(start[0], end[0])
    np.testing.assert_array_equal(start[1], end[1])


def test_a_teacher_trained_across_the_latch_reads_it_and_starts_as_its_init_file(tmp_path):
    """``env.latch_probability``: the actor reads ``wrench_latched`` too; started from a file
    that does not, the new input's weights start at zero, so the run starts as the file acts
    on either side of the latch."""
    import onnxruntime as ort

    from paint_data.formats.policy_file import LATCH_INPUT, read_spec
    from paint_data.sim.env_config import EnvConfig

    env = EnvConfig(oscillation_lowpass_s=1.0, latch_probability=0.5,
                    latched_wrench_observation="received")
    config = TeacherConfig(out=str(tmp_path / "t"), iterations=2, envs=4, episode_seconds=1.0,
                           steps_per_env=8, init_teacher=str(SHIPPED_TEACHER),
                           critic_warmup_iterations=1, learning_rate=0.0, env=env)
    assert config.actor_groups == ["policy", "wrench", LATCH_INPUT]
    summary = train_teacher(config, command="pytest latch teacher")
    assert read_spec(summary["teacher"]).inputs[LATCH_INPUT] == 1
    rng = np.random.default_rng(0)
    inputs = {"policy": rng.normal(size=(32, 144)).astype(np.float32),
              "wrench": rng.normal(0, 10, (32, 3)).astype(np.float32)}
    start = ort.InferenceSession(str(SHIPPED_TEACHER)).run(None, inputs)
    session = ort.InferenceSession(str(summary["teacher"]))
    for bit in (0.0, 1.0):
        end = session.run(None, {**inputs, LATCH_INPUT: np.full((32, 1), bit, np.float32)})
        np.testing.assert_allclose(end[0], start[0], atol=1e-5)
        np.testing.assert_allclose(end[1], start[1], atol=1e-6)


def test_the_kl_anchor_can_act_on_the_open_robots_only(tmp_path):
    """init_kl_scope open: the anchor's KL counts only the samples whose latch is open, so a
    run whose every episode starts latched adds none; the scope needs latched episodes."""
    from paint_data.sim.env_config import EnvConfig

    def run(latch_probability: float, name: str) -> list[float]:
        env = EnvConfig(oscillation_lowpass_s=1.0, latch_probability=latch_probability,
                        latched_wrench_observation="received", oscillation_threshold_n=1e6)
        config = TeacherConfig(out=str(tmp_path / name), iterations=3, envs=4,
                               episode_seconds=1.0, steps_per_env=8,
                               init_teacher=str(SHIPPED_TEACHER), critic_warmup_iterations=1,
                               init_kl_weight=1.0, init_kl_anchor=str(SHIPPED_TEACHER),
                               init_kl_scope="open", env=env)
        train_teacher(config, command="pytest open anchor")
        return _symmetry_losses(tmp_path / name)

    assert run(1.0, "latched") == [0.0, 0.0, 0.0]
    assert min(run(0.5, "mixed")[1:]) > 0.0
    with pytest.raises(ConfigError, match="latch_probability"):
        TeacherConfig(out=str(tmp_path / "x"), init_teacher=str(SHIPPED_TEACHER),
                      init_kl_weight=1.0, init_kl_scope="open")


def test_critic_warmup_freezes_the_actor_then_resets_the_step_size(tmp_path):
    from paint_data.models.actor_init import actor_from_policy_file, learn_with_critic_warmup
    from paint_data.models.teacher import build_runner

    config = TeacherConfig(out=str(tmp_path / "w"), iterations=3, envs=4, episode_seconds=1.0,
                           steps_per_env=8)
    runner = build_runner(config, None)
    actor_from_policy_file(runner.alg.actor, SHIPPED_TEACHER)
    initial = [p.detach().clone() for p in runner.alg.actor.parameters()]
    learn, calls = runner.learn, []

    def spy(iterations, **kwargs):
        calls.append((iterations, runner.alg.learning_rate))
        learn(iterations, **kwargs)
        calls[-1] += ([p.detach().clone() for p in runner.alg.actor.parameters()],)

    runner.learn = spy
    learn_with_critic_warmup(runner, 3, 2, 3e-4)
    (warm, _, after_warmup), (rest, lr, after) = calls
    assert (warm, rest, lr) == (2, 1, 3e-4)
    assert all(torch.equal(a, b) for a, b in zip(initial, after_warmup))
    assert any(not torch.equal(a, b) for a, b in zip(initial, after))
    assert runner.alg.actor.obs_normalizer.until == 0  # the copied normaliser stays frozen


@pytest.mark.parametrize("extra, needle", [
    (["--init-teacher", str(ESTIMATOR.parent.parent / "student" / "student.onnx")],
     "is a student policy, not a teacher"),
    (["--init-teacher", str(SHIPPED_TEACHER), "--history", "4"], "pass --history 8"),
    (["--init-teacher", str(SHIPPED_TEACHER), "--history", "16"], "reads H = 8, this run H = 16"),
    (["--init-teacher", str(SHIPPED_TEACHER), "--pure-rl"], "cannot start --pure-rl"),
])
def test_init_teacher_refusals_are_one_line_and_leave_nothing(tmp_path, extra, needle):
    import subprocess
    import sys

    out = tmp_path / "run"
    result = subprocess.run([sys.executable, "-c", "from paint_data.cli import main; main()",
                             "train-teacher", "--out", str(out), "--iterations", "1",
                             "--envs", "2", *extra], capture_output=True, text=True, timeout=300)
    assert result.returncode == 2, result.stderr[-2000:]
    assert needle in result.stderr and "Traceback" not in result.stderr
    assert not (out / "teacher_config.json").exists()


def test_init_default_arm_joints_puts_those_targets_at_the_default_pose(tmp_path):
    """The start with elbow roll and wrist at the default: those three action means are 0,
    the other six exactly the shipped teacher's."""
    import onnxruntime as ort

    config = TeacherConfig(out=str(tmp_path / "t"), iterations=2, envs=4, episode_seconds=1.0,
                           steps_per_env=8, init_teacher=str(SHIPPED_TEACHER),
                           init_default_arm_joints=[3, 4, 5], critic_warmup_iterations=1,
                           learning_rate=0.0)
    assert config.init_default_arm_joints == (3, 4, 5)
    summary = train_teacher(config, command="pytest init default arm")
    rng = np.random.default_rng(1)
    inputs = {"policy": rng.normal(size=(16, 144)).astype(np.float32),
              "wrench": rng.normal(0, 10, (16, 3)).astype(np.float32)}
    start, end = (ort.InferenceSession(str(p)).run(None, inputs)[0]
                  for p in (SHIPPED_TEACHER, summary["teacher"]))
    np.testing.assert_array_equal(end[:, 6:], 0.0)
    np.testing.assert_array_equal(end[:, :6], start[:, :6])
    assert np.abs(start[:, 6:]).mean() > 0.1  # the teacher itself holds them away from 0


@pytest.mark.parametrize("fields, needle", [
    ({"init_default_arm_joints": [6]}, "arm joints 0-5"),
    ({"init_default_arm_joints": [3]}, "pass --init-teacher PATH"),
    ({"init_default_arm_joints": [3], "init_teacher": str(SHIPPED_TEACHER),
      "embodiment": "legs"}, "has none"),
    ({"critic_warmup_iterations": -1}, "critic_warmup_iterations"),
    ({"init_kl_weight": 0.5}, "init_kl_weight acts on the start of --init-teacher"),
    ({"init_kl_weight": -1.0, "init_teacher": str(SHIPPED_TEACHER)}, "init_kl_weight"),
    ({"init_kl_scope": "led", "init_teacher": str(SHIPPED_TEACHER), "init_kl_weight": 0.1},
     "init_kl_scope must be one of all, unled"),
    ({"init_kl_scope": "unled", "init_teacher": str(SHIPPED_TEACHER)}, "set init_kl_weight"),
    ({"init_kl_anchor": "nowhere.onnx", "init_teacher": str(SHIPPED_TEACHER),
      "init_kl_weight": 0.1}, "nowhere.onnx"),
])
def test_bad_start_fields_are_refused(tmp_path, fields, needle):
    with pytest.raises(ConfigError, match=needle):
        TeacherConfig(out=str(tmp_path / "x"), **fields)


def test_init_kl_weight_anchors_ppo_to_the_start_it_writes(tmp_path):
    """With init_kl_weight the run writes its start (arm joints 3-5 at the default) as
    start.onnx and adds the KL to it to PPO's loss: zero while the actor is frozen, positive
    once it moves."""
    import onnxruntime as ort
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out = tmp_path / "kl"
    config = TeacherConfig(out=str(out), iterations=3, envs=4, episode_seconds=1.0,
                           steps_per_env=8, init_teacher=str(SHIPPED_TEACHER),
                           init_default_arm_joints=[3, 4, 5], critic_warmup_iterations=1,
                           init_kl_weight=1.0)
    train_teacher(config, command="pytest kl anchor")
    rng = np.random.default_rng(2)
    inputs = {"policy": rng.normal(size=(8, 144)).astype(np.float32),
              "wrench": rng.normal(0, 10, (8, 3)).astype(np.float32)}
    start, shipped = (ort.InferenceSession(str(p)).run(None, inputs)[0]
                      for p in (out / "start.onnx", SHIPPED_TEACHER))
    np.testing.assert_array_equal(start[:, 6:], 0.0)
    np.testing.assert_array_equal(start[:, :6], shipped[:, :6])
    symmetry = []
    for events in sorted(out.glob("events.out.tfevents.*")):
        accumulator = EventAccumulator(str(events))
        accumulator.Reload()
        symmetry += [e.value for e in accumulator.Scalars("Loss/symmetry")]
    assert len(symmetry) == 3 and symmetry[0] == 0.0 and min(symmetry[1:]) > 0.0, symmetry


def _symmetry_losses(out: Path) -> list[float]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    values = []
    for events in sorted(out.glob("events.out.tfevents.*")):
        accumulator = EventAccumulator(str(events))
        accumulator.Reload()
        values += [e.value for e in accumulator.Scalars("Loss/symmetry")]
    return values


def test_the_kl_anchor_can_be_another_file_and_act_on_the_unled_environments_only(tmp_path):
    """init_kl_anchor replaces the start as the anchor (no start.onnx is written);
    init_kl_scope unled marks the flat and rough batches only, so a run with every
    environment led pays no KL even after its actor moves, and one with half led does."""
    fields = dict(iterations=3, envs=4, episode_seconds=1.0, steps_per_env=8,
                  init_teacher=str(SHIPPED_TEACHER), critic_warmup_iterations=1,
                  init_kl_weight=1.0, init_kl_anchor=str(SHIPPED_TEACHER),
                  init_kl_scope="unled", rough_share=0.0)
    half = TeacherConfig(out=str(tmp_path / "half"), partner_share=0.5, **fields)
    assert [c.leader.kind for c in half.env_configs()] == [
        "scripted", "impedance-leader", "human-walker"]
    assert half.kl_anchored_batches() == {0}
    assert TeacherConfig(out=str(tmp_path / "x"), rough_share=0.25,
                         partner_share=0.5).kl_anchored_batches() is None
    led = TeacherConfig(out=str(tmp_path / "led"), partner_share=1.0,
                        partner_kinds=["impedance-leader"], **fields)
    assert led.kl_anchored_batches() == set()
    for config in (half, led):
        train_teacher(config, command="pytest scoped anchor")
        assert not (Path(config.out) / "start.onnx").exists()
    half_kl, led_kl = _symmetry_losses(tmp_path / "half"), _symmetry_losses(tmp_path / "led")
    assert half_kl[0] == 0.0 and min(half_kl[1:]) > 0.0, half_kl
    assert led_kl == [0.0, 0.0, 0.0], led_kl


def test_resuming_a_run_loads_its_checkpoint_without_a_new_warm_start(tmp_path):
    fields = dict(out=str(tmp_path / "r"), iterations=1, envs=2, episode_seconds=1.0,
                  steps_per_env=8, bc_steps=5, bc_epochs=1, save_interval=1)
    assert train_teacher(TeacherConfig(**fields))["bc_loss"] is not None
    resumed = train_teacher(TeacherConfig(**{**fields, "resume": True}))
    assert resumed["bc_loss"] is None


def test_the_partner_share_trains_beside_stiff_emergent_leaders_from_a_yaml_file(tmp_path):
    """partner_share adds one flat batch per emergent leader, each drawing its impedance
    factor per episode from partner_stiffness_scale_range; a YAML file sets them and a real
    PPO iteration runs on the mixture."""
    config = TeacherConfig(out=str(tmp_path / "x"), envs=16, partner_share=0.5,
                           partner_stiffness_scale_range=[2, 8])
    batches = config.env_configs()
    assert [(c.num_envs, c.terrain.kind, c.leader.kind, c.seed) for c in batches] == [
        (4, "flat", "scripted", 0), (4, "rough", "scripted", 1),
        (3, "flat", "impedance-leader", 2), (3, "flat", "human-walker", 3),
        (2, "flat", "robot-leader", 4)]
    assert all(c.leader.stiffness_scale_range == (2.0, 8.0) for c in batches[2:])
    assert batches[0].leader.stiffness_scale_range is None
    assert [c.leader.kind for c in TeacherConfig(out=str(tmp_path / "y")).env_configs()] == [
        "scripted", "scripted"]  # the default trains as every shipped teacher did
    saved = _train_from_yaml(tmp_path, "partner_share: 0.5\npartner_kinds: [robot-leader]\n"
                             "partner_stiffness_scale_range: [4, 16]\nbc_steps: 5\n"
                             "bc_epochs: 1\nepisode_seconds: 1.0\nsteps_per_env: 8\n"
                             "rough_share: 0.0\n", envs=4)
    assert saved["partner_kinds"] == ["robot-leader"]
    assert saved["partner_stiffness_scale_range"] == [4.0, 16.0]
    assert (tmp_path / "run" / "teacher.onnx").exists()


@pytest.mark.parametrize("fields,needle", [
    ({"partner_share": 0.9}, r"rough_share \+ partner_share"),
    ({"partner_kinds": ["scripted"]}, "partner_kinds"),
    ({"partner_kinds": []}, "partner_kinds"),
    ({"partner_stiffness_scale_range": [8, 2]}, "stiffness_scale_range"),
    ({"partner_stiffness_scale_range": [0, 2]}, "stiffness_scale_range")])
def test_bad_partner_fields_are_refused(tmp_path, fields, needle):
    with pytest.raises(ConfigError, match=needle):
        TeacherConfig(out=str(tmp_path / "x"), **fields)


@pytest.mark.parametrize("name", sorted(
    p.name for p in (Path(__file__).resolve().parents[1] / "pipelines/configs").glob("*.yaml")))
def test_every_probe_config_in_the_docs_resolves_to_what_it_says(name, tmp_path, teacher_data):
    """Each committed probe file loads as the docs run it (a teacher file continuing the
    shipped teacher, a student file or an estimator file by what it sets), and every field it
    sets is in the resolved config."""
    import yaml

    root = Path(__file__).resolve().parents[1]
    config = root / "pipelines/configs" / name
    teacher = str(root / "artifacts/teacher/teacher.onnx")
    fields = yaml.safe_load(config.read_text())
    if "dagger_rounds" in fields:
        command = ("train-student", "--dataset", str(teacher_data), "--teacher", teacher,
                   "--dagger-partner-teacher", teacher)
    elif "target" in fields:
        command = ("train-estimator", "--dataset", str(teacher_data))
    else:
        command = ("train-teacher", "--init-teacher", teacher)
    done = run_in_process(*command, "--config", str(config), "--out", str(tmp_path / "r"),
                          "--print-config", timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    resolved = yaml.safe_load(done.stdout)

    def check(sets: dict, got: dict, path: str) -> None:  # a section: each field it sets
        for field, value in sets.items():
            if isinstance(value, dict):
                check(value, got[field], f"{path}{field}.")
            else:
                assert got[field] == value, (path + field, got[field], value)

    check(fields, resolved, "")
    assert not (tmp_path / "r").exists()


def _tensors(checkpoint: Path) -> dict[str, torch.Tensor]:
    """Every tensor of a checkpoint's state dicts (model and optimizer), by a dotted name."""
    found: dict[str, torch.Tensor] = {}

    def walk(value, name):
        if isinstance(value, torch.Tensor):
            found[name] = value
        elif isinstance(value, dict):
            for key, item in value.items():
                walk(item, f"{name}.{key}")
        elif isinstance(value, (list, tuple)):
            for k, item in enumerate(value):
                walk(item, f"{name}.{k}")

    walk(torch.load(checkpoint, weights_only=False), "")
    return found


def test_an_unfinished_run_inside_a_reproduce_stage_starts_again_from_iteration_0(
        tmp_path, monkeypatch):
    """A run killed before its summary was written: outside a reproduction it is refused (a
    user's run is never deleted); inside the reproduce stage that owns the folder it trains
    again from iteration 0 to the same weights as the uninterrupted run."""
    from paint_data.models.teacher import checkpoints
    from paint_data.provenance import REPRODUCE_STAGE_ENV

    config = TeacherConfig(out=str(tmp_path / "stage" / "pure_rl_4"), iterations=2, envs=2,
                           episode_seconds=1.0, steps_per_env=8, save_interval=1, bc_steps=0)
    train_teacher(config)
    uninterrupted = _tensors(checkpoints(config.out)[-1])
    (Path(config.out) / "train_summary.json").unlink()  # killed before it finished
    monkeypatch.delenv(REPRODUCE_STAGE_ENV, raising=False)
    with pytest.raises(ConfigError, match="already holds a training run"):
        train_teacher(config)
    monkeypatch.setenv(REPRODUCE_STAGE_ENV, str(tmp_path / "other_stage"))
    with pytest.raises(ConfigError, match="already holds a training run"):
        train_teacher(config)
    monkeypatch.setenv(REPRODUCE_STAGE_ENV, str(tmp_path / "stage"))
    train_teacher(config)
    again = _tensors(checkpoints(config.out)[-1])
    assert len(uninterrupted) > 4 and again.keys() == uninterrupted.keys()
    for name, tensor in uninterrupted.items():
        assert torch.equal(again[name], tensor), name
    assert len(list(Path(config.out).glob("events.out.tfevents.*"))) == 1
