"""Student distillation: closed-form KL, tiny trainings on real collected data, policy files."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from cli_run import run

from paint_data.collect.run import CollectConfig, collect
from paint_data.errors import PaintDataError
from paint_data.models.student import train_student
from paint_data.models.student_config import StudentConfig
from paint_data.networks.gaussian import gaussian_kl
from paint_data.policies import make_policy
from paint_data.sim.env import EnvConfig, TransportEnv

TEACHER = Path(__file__).resolve().parents[1] / "artifacts" / "teacher" / "teacher.onnx"
ARCHIVED_TEACHER = TEACHER.parent / "v2" / "teacher.onnx"
SHORT = EnvConfig(episode_seconds=1.0)


def test_gaussian_kl_matches_torch_distributions():
    rng = np.random.default_rng(0)
    ms, mt = (torch.tensor(rng.normal(size=(5, 9))) for _ in range(2))
    ss, st = (torch.tensor(rng.uniform(0.1, 1.0, size=(5, 9))) for _ in range(2))
    expected = torch.distributions.kl_divergence(torch.distributions.Normal(ms, ss),
                                                 torch.distributions.Normal(mt, st)).sum(-1)
    torch.testing.assert_close(gaussian_kl(ms, ss, mt, st), expected)
    assert float(gaussian_kl(mt, st, mt, st).abs().max()) < 1e-12


# `teacher_data` (12 one-second episodes acted by the shipped teacher) is in conftest.py.


def test_kl_student_with_joint_estimator_learns_and_dagger_adds_a_labelled_round(
        teacher_data, tmp_path):
    config = StudentConfig(dataset=str(teacher_data), out=str(tmp_path / "s"), epochs=25,
                           patience=25, round_epochs=3, batch_size=256, dagger_rounds=1,
                           dagger_episodes=2, workers=1, teacher=str(TEACHER),
                           eval_episodes=1, eval_masses=(2.0,), env=SHORT, threads=1)
    result = train_student(config, command="test")
    offline = [r for r in result["curve"] if r["phase"] == "offline"]
    assert offline[-1]["train_loss"] < 0.5 * offline[0]["train_loss"]
    assert offline[-1]["val_estimator_loss"] < offline[0]["val_estimator_loss"]
    assert result["estimator"] == "joint"
    assert [p["phase"] for p in result["phases"]] == ["offline", "dagger_1"]
    assert result["phases"][1]["frames"] > result["phases"][0]["frames"]
    loop = result["phases"][1]["closed_loop"]["2"]
    assert np.isfinite(loop["lin_tracking_error"])
    round_info = json.loads((tmp_path / "s" / "dagger" / "round_1" / "meta" / "info.json")
                            .read_text())
    assert "teacher.action_mean" in round_info["features"]  # the teacher labelled it
    # The file acts like the trained module: a student policy file for the environment.
    env = TransportEnv(EnvConfig(num_envs=2, episode_seconds=1.0))
    policy = make_policy(f"student:{result['student']}", env)
    assert not policy.uses_privileged
    action = policy.act(env.reset(seed=0))
    assert action.shape == (2, 9) and np.isfinite(action).all()
    assert (tmp_path / "s" / "curve.png").stat().st_size > 1000


def test_dagger_partner_share_collects_part_of_each_round_with_emergent_leaders(
        teacher_data, tmp_path):
    config = StudentConfig(dataset=str(teacher_data), out=str(tmp_path / "s"), epochs=2,
                           round_epochs=1, batch_size=256, dagger_rounds=1, dagger_episodes=4,
                           dagger_partner_share=0.5, workers=1, teacher=str(TEACHER),
                           dagger_partner_teacher=str(ARCHIVED_TEACHER),
                           eval_episodes=0, env=SHORT, threads=1)
    # 2 of 4 episodes led, split evenly over the three leaders: 1, 1 and none; the led ones
    # labelled by the partner teacher.
    assert [(name, n, labeller) for name, n, _, labeller in config.dagger_collections()] == [
        ("", 2, str(TEACHER)), ("impedance-leader", 1, str(ARCHIVED_TEACHER)),
        ("human-walker", 1, str(ARCHIVED_TEACHER))]
    result = train_student(config, command="test")
    rounds = tmp_path / "s" / "dagger"
    assert sorted(p.name for p in rounds.iterdir()) == [
        "round_1", "round_1_human-walker", "round_1_impedance-leader"]
    for name, episodes, led in (("round_1", 2, False), ("round_1_impedance-leader", 1, True),
                                ("round_1_human-walker", 1, True)):
        info = json.loads((rounds / name / "meta" / "info.json").read_text())
        assert info["total_episodes"] == episodes
        assert "teacher.action_mean" in info["features"]
        assert ("observation.leader.reference" in info["features"]) == led, name
        labeller = ARCHIVED_TEACHER if led else TEACHER
        assert f"label_teacher: {labeller}" in (rounds / name / "meta" / "config.yaml").read_text()
    assert len(result["phases"][1]["datasets"]) == 4  # the offline data and three collections
    plain = StudentConfig(dataset=str(teacher_data), dagger_episodes=4, dagger_partner_share=0.5,
                          teacher=str(TEACHER))
    assert {labeller for *_, labeller in plain.dagger_collections()} == {str(TEACHER)}
    alone = StudentConfig(dataset=str(teacher_data), dagger_episodes=4)
    assert [(name, n) for name, n, *_ in alone.dagger_collections()] == [("", 4)]
    with pytest.raises(PaintDataError, match="dagger_partner_kinds"):
        StudentConfig(dataset=str(teacher_data), dagger_partner_kinds=("scripted",))
    with pytest.raises(PaintDataError, match="dagger_partner_share"):
        StudentConfig(dataset=str(teacher_data), dagger_partner_share=1.5)
    with pytest.raises(PaintDataError, match="no.onnx"):
        StudentConfig(dataset=str(teacher_data), dagger_partner_teacher=str(tmp_path / "no.onnx"))


def test_the_joint_estimator_can_learn_the_wrench_through_the_grasp(teacher_data, tmp_path):
    from paint_data.models.distillation import DistillationData
    from paint_data.models.estimator_data import EstimatorData

    frames = DistillationData([str(teacher_data)], 2, "received")
    np.testing.assert_array_equal(frames.data.wrench,
                                  EstimatorData(teacher_data, 2, target="received").wrench)
    config = StudentConfig(dataset=str(teacher_data), out=str(tmp_path / "s"), history=2,
                           epochs=15, patience=15, batch_size=256, eval_episodes=0, env=SHORT,
                           threads=1, estimator_target="received")
    curve = train_student(config, command="test")["curve"]
    assert curve[-1]["val_estimator_loss"] < curve[0]["val_estimator_loss"]
    with pytest.raises(PaintDataError, match="'grip'"):
        StudentConfig(dataset=str(teacher_data), estimator_target="grip")


def test_bc_baseline_without_estimator(teacher_data, tmp_path):
    config = StudentConfig(dataset=str(teacher_data), out=str(tmp_path / "bc"), epochs=10,
                           objective="mse", use_estimator=False, eval_episodes=0, env=SHORT,
                           threads=1, batch_size=256)
    result = train_student(config, command="test")
    curve = result["curve"]
    assert curve[-1]["train_loss"] < curve[0]["train_loss"]
    assert result["estimator"] == "none"


def test_student_bad_inputs(tmp_path):
    admittance = tmp_path / "adm"
    collect(CollectConfig(out=str(admittance), policy="admittance", episodes=2, batch_size=2,
                          env=SHORT, formats=("lerobot",)))
    with pytest.raises(PaintDataError, match="teacher.action_mean"):
        train_student(StudentConfig(dataset=str(admittance), out=str(tmp_path / "x"),
                                    eval_episodes=0), command="t")
    with pytest.raises(PaintDataError, match="--teacher"):
        StudentConfig(dataset=str(admittance), dagger_rounds=1)
    result = run("train-student", "--dataset", str(admittance), "--out", str(tmp_path / "y"),
                 "--objective", "ppo", timeout=120)
    assert result.returncode == 2 and "'ppo'" in result.stderr
    assert "Traceback" not in result.stderr


def test_a_filtered_student_carries_its_estimates_low_pass_from_step_to_step(
        teacher_data, tmp_path):
    """estimate_lowpass_s: the actor trains on each episode's filtered estimates, and the
    policy file runs the same filter per row, restarted by reset."""
    from paint_data.formats.policy_file import read_spec
    from paint_data.lowpass import episode_lowpass, lowpass_gain
    from paint_data.models.distillation import DistillationData
    from paint_data.models.finetune import FinetuneConfig

    config = StudentConfig(dataset=str(teacher_data), out=str(tmp_path / "f"), history=2,
                           epochs=3, batch_size=256, eval_episodes=0, env=SHORT, threads=1,
                           estimator_target="received", estimate_lowpass_s=0.5)
    result = train_student(config, command="test")
    saved = torch.load(tmp_path / "f" / "student.pt", weights_only=True)
    assert saved["estimate_lowpass_s"] == 0.5
    spec = read_spec(result["student"])
    assert spec.estimate_lowpass_s == 0.5 and spec.stateful
    # The training frames: the estimator's output over each episode through the recurrence.
    from paint_data.models.student import build_student

    frames = DistillationData([str(teacher_data)], 2, "received")
    model, _ = build_student(config, frames)
    model.load_state_dict(saved["state_dict"])
    frames.refresh_filtered(model)
    with torch.no_grad():
        raw = model.estimate(torch.from_numpy(
            frames.windows[np.arange(len(frames.data))].reshape(len(frames.data), -1))).numpy()
    gain = lowpass_gain(0.5, 0.02)
    episode = frames.data.episode_index
    first = np.r_[True, episode[1:] != episode[:-1]]
    np.testing.assert_allclose(frames.filtered[first], raw[first], rtol=1e-6)
    t = np.flatnonzero(~first)[:40]
    np.testing.assert_allclose(frames.filtered[t],
                               frames.filtered[t - 1] + gain * (raw[t] - frames.filtered[t - 1]),
                               rtol=1e-5, atol=1e-5)
    assert np.abs(frames.filtered - raw).max() > 1e-3  # the filter changes the actor's input
    np.testing.assert_allclose(episode_lowpass(raw, episode, 1.0), raw)  # gain 1: no filter
    # The policy file: the same recurrence step by step, per row, and reset restarts a row.
    env = TransportEnv(EnvConfig(num_envs=2, episode_seconds=1.0, history=2))
    policy = make_policy(f"student:{result['student']}", env)
    obs = env.reset(seed=0)
    policy.reset(np.arange(2))
    state = torch.full((2, 3), float("nan"))
    for step in range(4):
        if step == 2:
            policy.reset(np.array([1]))
            state[1] = float("nan")
        mean, _ = policy.distribution(obs)
        with torch.no_grad():
            expected, _, state = model.step(torch.from_numpy(obs["policy"]).float(), state)
        np.testing.assert_allclose(mean, expected.numpy(), rtol=1e-4, atol=1e-5)
        obs = env.step(np.clip(mean, -1, 1))[0]
    # an estimate of row 0 that has run 4 steps differs from its first-step answer
    with torch.no_grad():
        fresh, _ = model(torch.from_numpy(obs["policy"]).float())
    assert np.abs(policy.distribution(obs)[0] - fresh.numpy()).max() > 1e-6
    with pytest.raises(PaintDataError, match="use_estimator"):
        StudentConfig(dataset=str(teacher_data), use_estimator=False, objective="mse",
                      estimate_lowpass_s=0.5)
    with pytest.raises(PaintDataError, match="estimate_lowpass_s"):
        StudentConfig(dataset=str(teacher_data), estimate_lowpass_s=-1.0)
    with pytest.raises(PaintDataError, match="wrench_lowpass_order"):
        StudentConfig(dataset=str(teacher_data), estimate_lowpass_s=0.5,
                      env=EnvConfig(wrench_lowpass_s=0.5, wrench_lowpass_order=2))
    with pytest.raises(PaintDataError, match="filtered student"):
        FinetuneConfig(student=str(tmp_path / "f"), teacher=str(TEACHER),
                       out=str(tmp_path / "ft"))


def test_the_actor_can_start_as_the_teachers_and_stay_there_while_the_estimator_learns(
        teacher_data, tmp_path):
    """actor_init: teacher copies the teacher's actor exactly (beta in place of the wrench);
    freeze_actor then trains the estimator alone."""
    from paint_data.models.distillation import DistillationData
    from paint_data.models.student import build_student

    config = StudentConfig(dataset=str(teacher_data), out=str(tmp_path / "t"), epochs=15,
                           patience=15, batch_size=256, eval_episodes=0, env=SHORT, threads=1,
                           teacher=str(TEACHER), actor_init="teacher", freeze_actor=True)
    frames = DistillationData([str(teacher_data)], 8)
    model, trains_estimator = build_student(config, frames)
    assert trains_estimator
    env = TransportEnv(EnvConfig(num_envs=3, episode_seconds=1.0))
    obs = env.reset(seed=0)
    teacher = make_policy(f"teacher:{TEACHER}", env)
    for _ in range(3):
        obs = env.step(teacher.act(obs))[0]
    with torch.no_grad():
        mean, std = model(torch.from_numpy(obs["policy"]).float(),
                          torch.from_numpy(obs["wrench"]).float())
    teacher_mean, teacher_std = teacher.distribution(obs)
    np.testing.assert_allclose(mean.numpy(), teacher_mean, atol=1e-4)
    np.testing.assert_allclose(std.numpy(), teacher_std, rtol=1e-5)
    actor_before = {k: v.clone() for k, v in model.actor.state_dict().items()}
    result = train_student(config, command="test")
    trained = torch.load(tmp_path / "t" / "student.pt", weights_only=True)["state_dict"]
    for key, value in actor_before.items():
        torch.testing.assert_close(trained[f"actor.{key}"], value)
    assert result["curve"][-1]["val_estimator_loss"] < result["curve"][0]["val_estimator_loss"]
    with pytest.raises(PaintDataError, match="actor_init"):
        StudentConfig(dataset=str(teacher_data), actor_init="teacher")  # no teacher
    with pytest.raises(PaintDataError, match="actor_init"):
        StudentConfig(dataset=str(teacher_data), actor_init="expert", teacher=str(TEACHER))
    with pytest.raises(PaintDataError, match="student's H"):
        StudentConfig(dataset=str(teacher_data), actor_init="teacher", teacher=str(TEACHER),
                      history=4)
    with pytest.raises(PaintDataError, match="freeze_actor"):
        StudentConfig(dataset=str(teacher_data), freeze_actor=True, use_estimator=False,
                      objective="mse")
