"""RL fine-tuning of a distilled student with the paper's joint objective (Eq. 9).

    max  E[ sum_t r_t ] - lambda_KL * E[ sum_t KL(pi_S(. | o_t) || pi_T(. | o_t)) ]

The KL term is added to PPO's loss on every minibatch: the student's current Gaussian (the
PPO actor, differentiable) and the teacher's (its policy file, on the same stored
observations plus the true wrench) are compared in closed form, and lambda_KL times their mean
KL joins the surrogate and value losses (:class:`paint_data.models.policy_kl.TeacherKLLoss`,
in rsl_rl's extra-loss slot; rsl_rl logs the term as ``symmetry``). The actor is rsl_rl's MLP
initialised from the distilled student (same layers; the student's input normalisation
copied into rsl_rl's normaliser and frozen); it reads o_trans and the student's own
estimator output, which stays frozen. The result is exported like the student: one policy file
with the estimator inside.

    result = rl_finetune(FinetuneConfig(student="runs/student", teacher="teacher.onnx",
                                        out="runs/student/rl_finetune", iterations=300))
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import torch
from rsl_rl.runners import OnPolicyRunner

from paint_data.errors import ConfigError
from paint_data.eval.evaluate import evaluate
from paint_data.formats.estimator_file import load_estimator
from paint_data.formats.policy_file import read_spec
from paint_data.models.actor_init import actor_from_student, learn_with_critic_warmup
from paint_data.models.policy_kl import TeacherKLLoss
from paint_data.models.run_config import RunConfig
from paint_data.models.teacher import export_teacher
from paint_data.models.teacher_config import TeacherConfig, rsl_train_cfg
from paint_data.policies.exported import ExportedPolicy
from paint_data.sim.env import EnvConfig, TransportEnv
from paint_data.sim.vec_env import RslVecEnv
from paint_data.task import EVAL_MASSES_KG
from paint_data.threads import on_torch_threads, set_torch_threads
from paint_data.validation import (
    MAX_ENVS,
    check_count,
    check_number,
)

__all__ = ["FinetuneConfig", "rl_finetune", "TeacherKLLoss"]


@dataclass(kw_only=True)
class FinetuneConfig(RunConfig):
    """An RL fine-tuning run.

    Attributes:
        student: the student run directory (``student.pt`` and ``estimator.onnx`` from
            ``train-student``).
        teacher: the teacher policy file of the KL term.
        out: run directory (rsl_rl logs and checkpoints, ``student_rl.onnx``).
        iterations: PPO iterations.
        envs: environments (a quarter on rough terrain, as for the teacher).
        kl_weight: lambda_KL, the weight of the mean KL (nats) beside PPO's surrogate loss.
        learning_rate: PPO learning rate, fixed (small: the actor starts from a good policy).
        critic_warmup_iterations: first iterations train only the (fresh) critic, so the
            actor is not moved by advantages from an untrained value function.
        seed: environment and torch seed.
        eval_episodes: closed-loop evaluation episodes per mass afterwards (0: none).
        threads: CPU threads of the physics batch, the LL and torch (as for the teacher).
    """

    student: str
    teacher: str
    iterations: int = 300
    envs: int = 64
    kl_weight: float = 1.0
    learning_rate: float = 3e-5
    critic_warmup_iterations: int = 100
    eval_episodes: int = 8
    threads: int = 1

    def __post_init__(self) -> None:
        super().__post_init__()
        check_count(self.iterations, "--rl-iterations")
        check_count(self.envs, "envs", 1, MAX_ENVS)
        check_number(self.kl_weight, "--kl-weight", 0.0, 1000.0)
        check_count(self.eval_episodes, "--eval-episodes", 0, MAX_ENVS)
        for name in ("student.pt", "estimator.onnx"):
            if not (Path(self.student) / name).exists():
                raise ConfigError(f"{Path(self.student) / name} does not exist: fine-tuning "
                                  "needs a student trained with an estimator (train-student)")
        saved = torch.load(Path(self.student) / "student.pt", weights_only=True)
        if saved.get("estimate_lowpass_s"):
            raise ConfigError(f"{self.student} is a filtered student (estimate_lowpass_s "
                              f"{saved['estimate_lowpass_s']} s): RL fine-tuning runs "
                              "stateless actors only; fine-tune a student without the filter")


def rl_finetune(config: FinetuneConfig, command: str = "") -> dict:
    """Fine-tune the student with PPO plus lambda_KL * KL to the teacher; return a summary."""
    torch.manual_seed(config.seed)
    set_torch_threads(1)  # rollouts; PPO's updates run on config.threads
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    saved = torch.load(Path(config.student) / "student.pt", weights_only=True)
    estimator_path = str(Path(config.student) / "estimator.onnx")
    estimator = load_estimator(estimator_path)
    teacher_cfg = TeacherConfig(out=str(out), iterations=config.iterations, envs=config.envs,
                                history=max(saved["history"], read_spec(config.teacher).history),
                                seed=config.seed,
                                bc_steps=0, learning_rate=config.learning_rate,
                                estimator=estimator_path, threads=config.threads,
                                embodiment=estimator.embodiment.name)
    env_configs = teacher_cfg.env_configs()
    envs = [TransportEnv(c) for c in env_configs]
    teacher = ExportedPolicy(config.teacher, envs[0], kind="teacher")
    vec_env = RslVecEnv(envs, estimator)
    train_cfg = rsl_train_cfg(teacher_cfg)
    train_cfg["algorithm"]["schedule"] = "fixed"
    runner = OnPolicyRunner(vec_env, train_cfg, log_dir=str(out), device="cpu")
    runner.alg.update = on_torch_threads(runner.alg.update, config.threads)
    actor = runner.alg.actor
    actor_from_student(actor, saved)
    penalty = TeacherKLLoss(teacher, config.kl_weight)
    runner.alg.symmetry = penalty
    started = time.perf_counter()
    learn_with_critic_warmup(runner, config.iterations, config.critic_warmup_iterations,
                             config.learning_rate)
    seconds = time.perf_counter() - started
    spec_env = replace(env_configs[0], history=saved["history"])
    path = export_teacher(runner, out / "student_rl.onnx", spec_env,
                          command or f"rl_finetune({asdict(config)})", estimator=estimator_path)
    summary = {"student_rl": str(path), "iterations": config.iterations, "seconds": seconds,
               "kl_weight": config.kl_weight, "final_mean_kl": penalty.last_mean_kl}
    if config.eval_episodes:
        summary["closed_loop"] = evaluate(
            f"student:{path}", EnvConfig(history=teacher_cfg.history,
                                         embodiment=teacher_cfg.embodiment),
            list(EVAL_MASSES_KG),
            config.eval_episodes, config.seed)["per_mass"]
    (out / "finetune_summary.json").write_text(json.dumps(summary, indent=2))
    return summary
