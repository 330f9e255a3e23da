"""The deployable student (paper Sec. III-D2): pi_S(o_trans, beta_est), distilled from datasets.

The student reads only the ``policy`` observation (o_trans, H frames of arm proprioception).
An intent estimator inside the same graph turns the last frames into beta_est = (Fx, Fy,
tau_z); the actor MLP (128, 128, 128) maps [o_trans, beta_est] to a diagonal Gaussian over the
normalised HL action. Objectives:

    ``kl``   KL(pi_S || pi_T) in closed form per frame, against the teacher's Gaussian stored in
             the dataset (``teacher.action_mean`` / ``teacher.action_std``): PAINT;
    ``mse``  squared error of the means only, no estimator: the paper's BC-distillation
             baseline.

The estimator is either loaded frozen from an estimator file (``estimator``) or trained jointly
with Eq. 8 on the same frames (its output is detached before the actor, so the KL term does
not pull it away from the wrench). ``dagger_rounds`` then alternates: collect episodes with the
student acting and the teacher labelling (``collect --label-teacher``), add them to the data,
retrain; each round is evaluated closed loop so the gain over offline KL is measured.

    result = train_student(StudentConfig(dataset="data/datasets/teacher_rhr512",
                                         teacher="artifacts/teacher/teacher.onnx",
                                         out="runs/student", dagger_rounds=2))

This module is the runner (build, DAgger rounds, export, closed-loop evaluation); the pieces
it runs live beside it:

    models/student_config.py     StudentConfig, OBJECTIVES
    models/distillation.py       DistillationData, the losses, fit_student
    networks/student_actor.py    StudentActor, the module the policy file is exported from
    networks/gaussian.py         gaussian_kl
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from paint_data.collect.run import CollectConfig, collect
from paint_data.config import CONFIG_FILE_NAME, dump_config, write_config
from paint_data.datasets.loader import dataset_embodiment
from paint_data.eval.evaluate import evaluate
from paint_data.eval.plots import plot_loss_curve
from paint_data.formats.estimator_file import (
    EstimatorSpec,
    checked_estimator_spec,
    export_estimator,
    torch_estimator,
)
from paint_data.formats.policy_file import PolicySpec, export_policy
from paint_data.models.actor_init import student_actor_from_policy_file
from paint_data.models.distillation import DistillationData, fit_student
from paint_data.models.mlp_estimator import input_statistics
from paint_data.models.student_config import StudentConfig
from paint_data.networks.mlp import WrenchNet, mlp
from paint_data.networks.student_actor import FilteredStudentGraph, StudentActor
from paint_data.sim.embodiment import check_history_fits, get_embodiment
from paint_data.threads import set_torch_threads

__all__ = ["train_student", "build_student", "export_student", "evaluate_student"]


def build_student(config: StudentConfig,
                  frames: DistillationData) -> tuple[StudentActor, bool]:
    """The untrained student of ``config``, normalised on the training frames of ``frames``,
    and whether its estimator is trained jointly (False: frozen from a file, or none).

    Its action std starts at the teacher's (geometric mean over the first 10,000 training
    frames); with the ``mse`` objective the std stays there. ``actor_init: teacher`` starts
    the actor (and its std) as the teacher's; ``freeze_actor`` keeps it there.
    """
    train = frames.splits["train"]
    x = frames.data.windows(train)
    obs_mean, obs_std, wrench_mean, wrench_std = input_statistics(x, frames.data.wrench[train])
    estimator, trains_estimator = None, False
    body = get_embodiment(config.env.embodiment)
    estimator_history = config.estimator_history or config.history
    if config.use_estimator and config.estimator:
        estimator = torch_estimator(config.estimator)
        estimator_history = estimator.history
        for p in estimator.parameters():
            p.requires_grad_(False)
    elif config.use_estimator:
        check_history_fits(estimator_history, config.history, "the jointly trained estimator")
        width = body.o_trans_width(estimator_history)  # its inputs: the last frames of o_trans
        estimator = WrenchNet(mlp(width, (128, 128, 128)), obs_mean[-width:], obs_std[-width:],
                              wrench_mean, wrench_std, frame_dim=body.frame_dim)
        trains_estimator = True
    teacher_std = float(np.exp(np.log(frames.teacher_std[train[:10000]]).mean()))
    model = StudentActor(config.history, estimator, estimator_history, obs_mean, obs_std,
                         wrench_std, init_std=teacher_std, embodiment=body,
                         estimate_lowpass_s=config.estimate_lowpass_s)
    if config.actor_init == "teacher":
        student_actor_from_policy_file(model, config.teacher)
    if config.objective == "mse" or config.freeze_actor:  # BC: the std is the teacher's
        model.log_std.requires_grad_(False)
    if config.freeze_actor:
        for p in model.actor.parameters():
            p.requires_grad_(False)
    return model, trains_estimator


def export_student(model: StudentActor, path: Path, config: StudentConfig, command: str,
                   metrics: dict) -> Path:
    """Write ``model`` as a ``student`` kind policy file for ``config``'s environment (a
    filtered student's graph carries its filter state: ``FilteredStudentGraph``)."""
    spec = PolicySpec.for_env(replace(config.env_config, history=config.history), "student",
                              produced_by=command, metrics=metrics,
                              estimate_lowpass_s=model.estimate_lowpass_s)
    graph = FilteredStudentGraph(model) if model.estimate_lowpass_s else model
    return export_policy(graph.eval(), path, spec)


def evaluate_student(path: Path, config: StudentConfig) -> dict | None:
    """Closed-loop metrics per mass of the policy file ``path`` (None: no evaluation asked)."""
    if config.eval_episodes < 1:
        return None
    return evaluate(f"student:{path}", config.env_config, list(config.eval_masses),
                    config.eval_episodes, config.seed)["per_mass"]


def train_student(config: StudentConfig, command: str | None = None,
                  progress: Callable[[str, int, dict], None] | None = None) -> dict:
    """Offline distillation, then DAgger rounds; writes ``student.onnx`` (the last phase's),
    ``student_offline.onnx``, ``student.pt`` (torch weights, for RL fine-tuning),
    ``estimator.onnx`` (the estimator inside the student, when it has one), ``metrics.json``
    and ``curve.png`` to ``config.out``."""
    command = command or f"train_student({json.dumps(dump_config(config))})"
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    if config.threads:
        set_torch_threads(config.threads)
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    roots = list(config.dataset) if isinstance(config.dataset, list | tuple) else \
        [config.dataset]
    # the dataset decides the embodiment: its o_trans, its actions, the DAgger environment
    config = replace(config, env=replace(config.env, embodiment=dataset_embodiment(roots)))
    if config.estimator:
        checked_estimator_spec(config.estimator, config.history,
                               get_embodiment(config.env.embodiment))
    frames = DistillationData(roots, config.history, config.estimator_target)
    model, trains_estimator = build_student(config, frames)
    started = time.perf_counter()
    curve = fit_student(model, frames, config, config.epochs, trains_estimator, rng, progress,
                        "offline")
    phases = [{"phase": "offline", "datasets": list(roots), "frames": len(frames.data),
               "seconds": time.perf_counter() - started}]
    path = export_student(model, out / "student_offline.onnx", config, command, {})
    phases[-1]["closed_loop"] = evaluate_student(path, config)
    for round_index in range(1, config.dagger_rounds + 1):
        started = time.perf_counter()
        for k, (name, episodes, env, labeller) in enumerate(config.dagger_collections()):
            round_dir = out / "dagger" / (f"round_{round_index}" + (f"_{name}" if name else ""))
            collect(CollectConfig(out=str(round_dir), policy=f"student:{path}",
                                  episodes=episodes, env=env,
                                  seed=config.seed * 1000 + round_index + 100 * k,
                                  workers=config.workers,
                                  threads=None if config.threads is None else
                                  max(1, config.threads // config.workers),
                                  formats=("lerobot",), label_teacher=labeller,
                                  resume=(round_dir / "meta" / "info.json").exists()))
            roots.append(str(round_dir))
        frames = DistillationData(roots, config.history, config.estimator_target)
        curve += fit_student(model, frames, config, config.round_epochs, trains_estimator, rng,
                             progress, f"dagger_{round_index}")
        path = export_student(model, out / f"student_dagger_{round_index}.onnx", config,
                              command, {})
        phases.append({"phase": f"dagger_{round_index}", "datasets": list(roots),
                       "frames": len(frames.data), "seconds": time.perf_counter() - started,
                       "closed_loop": evaluate_student(path, config)})
    final = export_student(model, out / "student.onnx", config, command,
                    {"closed_loop": phases[-1]["closed_loop"]})
    torch.save({"state_dict": model.state_dict(), "history": config.history,
                "estimator_history": model.estimator_history,
                "estimate_lowpass_s": model.estimate_lowpass_s,
                "embodiment": model.embodiment.name}, out / "student.pt")
    if model.estimator is not None:  # the student's own estimator, for online error reports
        export_estimator(model.estimator, out / "estimator.onnx",
                         EstimatorSpec(kind="mlp", history=model.estimator_history,
                                       frame_dim=model.embodiment.frame_dim,
                                       produced_by=command,
                                       contract=model.embodiment.contract()))
    result = {"student": str(final), "config": dump_config(config),
              "produced_by": command, "phases": phases, "curve": curve,
              "estimator": "frozen" if config.estimator else (
                  "joint" if trains_estimator else "none")}
    (out / "metrics.json").write_text(json.dumps(result, indent=2))
    write_config(out / CONFIG_FILE_NAME, config, header=f"resolved config of: {command}")
    plot_loss_curve(curve, out / "curve.png", "distillation loss")
    return result
