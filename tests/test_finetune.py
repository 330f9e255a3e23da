"""RL fine-tuning of a distilled student (paint_data/models/finetune.py)."""

from pathlib import Path

import numpy as np
import pytest
import torch

from paint_data.errors import PaintDataError
from paint_data.models import finetune
from paint_data.models.finetune import FinetuneConfig, TeacherKLLoss, rl_finetune
from paint_data.models.student import train_student
from paint_data.models.student_config import StudentConfig
from paint_data.policies import make_policy
from paint_data.sim.env import EnvConfig, TransportEnv

TEACHER = Path(__file__).resolve().parents[1] / "artifacts" / "teacher" / "teacher.onnx"
SHORT = EnvConfig(episode_seconds=1.0)
FRAME = 18  # values per o_trans frame


class RecordingKL(TeacherKLLoss):
    """The KL term, keeping the observations of the last minibatch it scored."""

    last = None

    def compute_loss(self, actor, batch, original_batch_size):
        obs = batch.observations[:original_batch_size]
        RecordingKL.last = {k: obs[k].numpy().copy() for k in ("policy", "wrench")}
        return super().compute_loss(actor, batch, original_batch_size)


def test_rl_finetune_starts_from_the_student_and_exports_a_student_file(
        teacher_data, tmp_path, monkeypatch):
    """With a zero learning rate PPO leaves the actor as initialised: the fine-tuned file then
    acts exactly like the distilled student, so the initialisation is the student."""
    run = tmp_path / "s"
    train_student(StudentConfig(dataset=str(teacher_data), out=str(run), epochs=3,
                                batch_size=256, eval_episodes=0, env=SHORT, threads=1),
                  command="test")
    monkeypatch.setattr(finetune, "TeacherKLLoss", RecordingKL)
    summary = rl_finetune(FinetuneConfig(student=str(run), teacher=str(TEACHER),
                                         out=str(run / "rl"), iterations=1, envs=4,
                                         learning_rate=0.0, eval_episodes=0), command="test")
    env = TransportEnv(EnvConfig(num_envs=3, episode_seconds=1.0))
    obs = env.reset(seed=1)
    distilled = make_policy(f"student:{run / 'student.onnx'}", env).distribution(obs)
    tuned = make_policy(f"student:{summary['student_rl']}", env).distribution(obs)
    np.testing.assert_allclose(tuned[0], distilled[0], atol=1e-4)
    np.testing.assert_allclose(tuned[1], distilled[1], atol=1e-6)

    # final_mean_kl is KL(student || teacher) on the last minibatch, recomputed here from its
    # observations with the exported files (the student reads o_trans, the teacher also the
    # true wrench) and torch's own Normal KL.
    seen = RecordingKL.last
    assert seen is not None and len(seen["policy"]) > 0
    big = TransportEnv(EnvConfig(num_envs=1, history=seen["policy"].shape[1] // FRAME))
    student = make_policy(f"student:{summary['student_rl']}", big).distribution(seen)
    teacher = make_policy(f"teacher:{TEACHER}", big).distribution(seen)
    normal = [torch.distributions.Normal(torch.tensor(m), torch.tensor(s))
              for m, s in (student, teacher)]
    kl = float(torch.distributions.kl_divergence(*normal).sum(-1).mean())
    assert summary["final_mean_kl"] == pytest.approx(kl, rel=1e-3, abs=1e-5)
    assert kl > 1e-3  # the 3-epoch student is not the teacher: the check above has teeth
    with pytest.raises(PaintDataError, match="student.pt"):
        FinetuneConfig(student=str(tmp_path / "none"), teacher=str(TEACHER), out="x")
