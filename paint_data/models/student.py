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
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import torch
from torch import nn

from paint_data.config import dump_config
from paint_data.datasets.writer import DatasetError
from paint_data.errors import ConfigError
from paint_data.models.early_stopping import EarlyStopping
from paint_data.models.estimator_data import EstimatorData
from paint_data.models.mlp_estimator import WrenchNet, input_statistics, mlp
from paint_data.sim.env import FRAME_DIM, EnvConfig

__all__ = ["StudentConfig", "StudentActor", "train_student", "gaussian_kl", "OBJECTIVES"]

OBJECTIVES = ("kl", "mse")
MEAN_KEY, STD_KEY = "teacher.action_mean", "teacher.action_std"


@dataclass
class StudentConfig:
    """One student training run (offline distillation, then optional DAgger rounds).

    Attributes:
        dataset: dataset(s) with teacher labels (teacher acting or ``--label-teacher``).
        out: run directory.
        history: H of o_trans the student reads (the environment's ``--history``).
        objective: ``kl`` (PAINT) or ``mse`` (BC distillation of the teacher's mean).
        use_estimator: give the actor beta_est (False for the BC baseline).
        estimator: a frozen estimator file, or None to train one jointly (Eq. 8).
        estimator_history: H of the jointly trained estimator (None: ``history``).
        estimator_weight: weight of Eq. 8 (N², (N·m)²) beside the KL when trained jointly.
        teacher: the teacher policy file that labels DAgger rounds (needed when
            ``dagger_rounds`` > 0).
        epochs: most epochs of the offline phase.
        round_epochs: most epochs after each DAgger round.
        batch_size: frames per gradient step.
        learning_rate: Adam step size.
        patience: epochs without a better validation loss before stopping.
        dagger_rounds: DAgger rounds after the offline phase.
        dagger_episodes: episodes collected per round.
        workers: collection worker processes.
        eval_episodes: closed-loop evaluation episodes per mass after each phase (0: none).
        eval_masses: masses (kg) of those evaluations.
        seed: split, training, collection and evaluation seed.
        threads: torch CPU threads (None: torch's default).
        env: the environment DAgger rounds and evaluations run in (its ``history`` is raised
            to the student's H if shorter).
    """

    dataset: str | list[str]
    out: str = "runs/student"
    history: int = 8
    objective: str = "kl"
    use_estimator: bool = True
    estimator: str | None = None
    estimator_history: int | None = None
    estimator_weight: float = 0.01
    teacher: str | None = None
    epochs: int = 40
    round_epochs: int = 15
    batch_size: int = 1024
    learning_rate: float = 1e-3
    patience: int = 6
    dagger_rounds: int = 0
    dagger_episodes: int = 128
    workers: int = 2
    eval_episodes: int = 8
    eval_masses: tuple[float, ...] = (2.0, 4.0, 8.0)
    seed: int = 0
    threads: int | None = None
    env: EnvConfig = field(default_factory=EnvConfig)

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise ConfigError(f"unknown objective {self.objective!r}; choose kl or mse")
        if self.history < 1:
            raise ConfigError(f"--history must be >= 1, got {self.history}")
        if self.dagger_rounds < 0 or self.epochs < 1 or self.round_epochs < 1:
            raise ConfigError("--dagger-rounds must be >= 0 and epochs >= 1")
        if self.dagger_rounds and not self.teacher:
            raise ConfigError("DAgger rounds need --teacher PATH to label the student's data")
        if self.teacher is not None:
            from paint_data.policies.exported import checked_spec

            checked_spec(self.teacher, "teacher")
        if self.estimator is not None:
            if not self.use_estimator:
                raise ConfigError("--estimator given but the student uses no estimator")
            from paint_data.models.estimator_file import checked_estimator_spec

            checked_estimator_spec(self.estimator, self.history)

    @property
    def env_config(self) -> EnvConfig:
        """The environment of DAgger rounds and evaluations: it keeps at least the student's
        H frames (policy files read the last H frames they need)."""
        return replace(self.env, history=max(self.history, self.env.history))


class StudentActor(nn.Module):
    """o_trans (n, H*18) -> (action_mean, action_std), estimator inside.

    Args:
        history: H frames of o_trans.
        estimator: a ``WrenchNet`` on the last ``estimator.history`` frames, or None.
        estimator_history: frames the estimator reads.
        obs_mean, obs_std: o_trans normalisation (H*18,).
        wrench_scale: beta_est is divided by this (3,) before the actor.
        hidden: actor hidden widths.
        init_std: initial action std (normalised action units).
    """

    def __init__(self, history: int, estimator: WrenchNet | None, estimator_history: int,
                 obs_mean, obs_std, wrench_scale, hidden=(128, 128, 128),
                 init_std: float = 0.3):
        super().__init__()
        self.history, self.estimator_history = history, estimator_history
        self.estimator = estimator
        extra = 3 if estimator is not None else 0
        self.actor = mlp(history * FRAME_DIM + extra, hidden, 9)
        self.log_std = nn.Parameter(torch.full((9,), math.log(init_std)))
        self.register_buffer("obs_mean", torch.tensor(np.array(obs_mean, dtype=np.float32)))
        self.register_buffer("obs_std", torch.tensor(np.array(obs_std, dtype=np.float32)))
        self.register_buffer("wrench_scale",
                             torch.tensor(np.array(wrench_scale, dtype=np.float32)))

    def estimate(self, policy: torch.Tensor) -> torch.Tensor:
        return self.estimator(policy[:, -self.estimator_history * FRAME_DIM:])

    def forward(self, policy: torch.Tensor, beta: torch.Tensor | None = None):
        x = (policy - self.obs_mean) / self.obs_std
        if self.estimator is not None:
            beta = self.estimate(policy) if beta is None else beta
            x = torch.cat([x, beta / self.wrench_scale], dim=1)
        mean = self.actor(x)
        return mean, torch.exp(self.log_std).expand_as(mean)


def gaussian_kl(mean_s, std_s, mean_t, std_t) -> torch.Tensor:
    """KL(N(mean_s, std_s) || N(mean_t, std_t)) of diagonal Gaussians, summed over dims."""
    var_s, var_t = std_s ** 2, std_t ** 2
    return (torch.log(std_t / std_s) + (var_s + (mean_s - mean_t) ** 2) / (2 * var_t)
            - 0.5).sum(dim=-1)


# ---------------------------------------------------------------------------- data
class _Frames:
    """Training arrays of the student: windows (lazy), teacher labels and wrenches."""

    def __init__(self, roots, history: int):
        self.data = EstimatorData(roots, history)
        columns = []
        for key in (MEAN_KEY, STD_KEY):
            if any(key not in s.table.column_names for s in self.data.sources):
                bad = next(s.root for s in self.data.sources
                           if key not in s.table.column_names)
                raise DatasetError(f"{bad} has no {key!r}: collect it with a teacher acting or "
                                   "with --label-teacher PATH")
            columns.append(np.concatenate([np.asarray(s.column(key), dtype=np.float32)
                                           for s in self.data.sources]))
        self.teacher_mean, self.teacher_std = columns
        self.windows = self.data.windows(np.arange(len(self.data)))  # lazy o_trans windows
        self.splits = self.data.split(0.1, 0.0, seed=0) if len(self.data.episodes) > 10 else \
            {"train": np.arange(len(self.data)), "val": np.arange(len(self.data))}


def _losses(model: StudentActor, batch, config: StudentConfig, train_estimator: bool):
    policy, mean_t, std_t, wrench = batch
    beta = None
    est_loss = torch.zeros(())
    if model.estimator is not None:
        beta = model.estimate(policy)
        if train_estimator:
            est_loss = ((beta - wrench) ** 2).sum(dim=1).mean()  # Eq. 8
        beta = beta.detach()
    mean_s, std_s = model(policy, beta)
    if config.objective == "kl":
        main = gaussian_kl(mean_s, std_s, mean_t, std_t).mean()
    else:
        main = ((mean_s - mean_t) ** 2).sum(dim=1).mean()
    return main, est_loss


def _batch(frames: _Frames, index: np.ndarray):
    x = frames.windows[index].reshape(len(index), -1)
    return (torch.from_numpy(x), torch.from_numpy(frames.teacher_mean[index]),
            torch.from_numpy(frames.teacher_std[index]),
            torch.from_numpy(frames.data.wrench[index].astype(np.float32)))


def _fit(model: StudentActor, frames: _Frames, config: StudentConfig, epochs: int,
         train_estimator: bool, rng: np.random.Generator,
         progress: Callable[[str, int, dict], None] | None, phase: str) -> list[dict]:
    params = [p for n, p in model.named_parameters()
              if train_estimator or not n.startswith("estimator.")]
    optimiser = torch.optim.Adam(params, lr=config.learning_rate)
    train, val = frames.splits["train"], frames.splits["val"]
    val_pick = np.sort(rng.choice(val, min(len(val), 20_000), replace=False))
    val_batch = _batch(frames, val_pick)
    curve, stopper = [], EarlyStopping(config.patience)
    for epoch in range(epochs):
        started = time.perf_counter()
        model.train()
        order = rng.permutation(train)
        total = 0.0
        for begin in range(0, len(order), config.batch_size):
            index = np.sort(order[begin:begin + config.batch_size])
            main, est = _losses(model, _batch(frames, index), config, train_estimator)
            loss = main + config.estimator_weight * est
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            total += float(main.detach()) * len(index)
        model.eval()
        with torch.no_grad():
            val_main, val_est = _losses(model, val_batch, config, train_estimator)
        record = {"phase": phase, "epoch": epoch + 1, "train_loss": total / len(order),
                  "val_loss": float(val_main), "val_estimator_loss": float(val_est),
                  "seconds": time.perf_counter() - started}
        curve.append(record)
        if progress is not None:
            progress(phase, epoch + 1, record)
        if stopper.update(record["val_loss"], model, epoch + 1):
            break
    stopper.restore(model)
    return curve


def _build(config: StudentConfig, frames: _Frames) -> tuple[StudentActor, bool]:
    from paint_data.models.estimator_file import check_history, torch_estimator

    train = frames.splits["train"]
    x = frames.data.windows(train)
    obs_mean, obs_std, wrench_mean, wrench_std = input_statistics(x, frames.data.wrench[train])
    estimator, trains_estimator = None, False
    estimator_history = config.estimator_history or config.history
    if config.use_estimator and config.estimator:
        estimator = torch_estimator(config.estimator)
        estimator_history = estimator.history
        for p in estimator.parameters():
            p.requires_grad_(False)
    elif config.use_estimator:
        check_history(estimator_history, config.history, "trained jointly")
        width = estimator_history * FRAME_DIM  # its inputs: the last frames of o_trans
        estimator = WrenchNet(mlp(width, (128, 128, 128)), obs_mean[-width:], obs_std[-width:],
                              wrench_mean, wrench_std)
        trains_estimator = True
    teacher_std = float(np.exp(np.log(frames.teacher_std[train[:10000]]).mean()))
    model = StudentActor(config.history, estimator, estimator_history, obs_mean, obs_std,
                         wrench_std, init_std=teacher_std)
    if config.objective == "mse":  # BC: the mean is learned, the std is the teacher's
        model.log_std.requires_grad_(False)
    return model, trains_estimator


def _export(model: StudentActor, path: Path, config: StudentConfig, command: str,
            metrics: dict) -> Path:
    from paint_data.policies.exported import PolicySpec, export_policy

    spec = PolicySpec.for_env(replace(config.env_config, history=config.history), "student",
                              produced_by=command, metrics=metrics)
    return export_policy(model.eval(), path, spec)


def _evaluate(path: Path, config: StudentConfig) -> dict | None:
    if config.eval_episodes < 1:
        return None
    from paint_data.eval.evaluate import evaluate

    return evaluate(f"student:{path}", config.env_config, list(config.eval_masses),
                    config.eval_episodes, config.seed)["per_mass"]


def train_student(config: StudentConfig, command: str | None = None,
                  progress: Callable[[str, int, dict], None] | None = None) -> dict:
    """Offline distillation, then DAgger rounds; writes ``student.onnx`` (the last phase's),
    ``student_offline.onnx``, ``student.pt`` (torch weights, for RL fine-tuning),
    ``estimator.onnx`` (the estimator inside the student, when it has one), ``metrics.json``
    and ``curve.png`` to ``config.out``."""
    from paint_data.collect.run import CollectConfig, collect

    command = command or f"train_student({json.dumps(dump_config(config))})"
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    if config.threads:
        torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    roots = list(config.dataset) if isinstance(config.dataset, list | tuple) else \
        [config.dataset]
    frames = _Frames(roots, config.history)
    model, trains_estimator = _build(config, frames)
    started = time.perf_counter()
    curve = _fit(model, frames, config, config.epochs, trains_estimator, rng, progress,
                 "offline")
    phases = [{"phase": "offline", "datasets": list(roots), "frames": len(frames.data),
               "seconds": time.perf_counter() - started}]
    path = _export(model, out / "student_offline.onnx", config, command, {})
    phases[-1]["closed_loop"] = _evaluate(path, config)
    for round_index in range(1, config.dagger_rounds + 1):
        started = time.perf_counter()
        round_dir = out / "dagger" / f"round_{round_index}"
        collect(CollectConfig(out=str(round_dir), policy=f"student:{path}",
                              episodes=config.dagger_episodes, env=config.env_config,
                              seed=config.seed * 1000 + round_index, workers=config.workers,
                              formats=("lerobot",), label_teacher=config.teacher,
                              resume=(round_dir / "meta" / "info.json").exists()))
        roots.append(str(round_dir))
        frames = _Frames(roots, config.history)
        curve += _fit(model, frames, config, config.round_epochs, trains_estimator, rng,
                      progress, f"dagger_{round_index}")
        path = _export(model, out / f"student_dagger_{round_index}.onnx", config, command, {})
        phases.append({"phase": f"dagger_{round_index}", "datasets": list(roots),
                       "frames": len(frames.data), "seconds": time.perf_counter() - started,
                       "closed_loop": _evaluate(path, config)})
    final = _export(model, out / "student.onnx", config, command,
                    {"closed_loop": phases[-1]["closed_loop"]})
    torch.save({"state_dict": model.state_dict(), "history": config.history,
                "estimator_history": model.estimator_history}, out / "student.pt")
    if model.estimator is not None:  # the student's own estimator, for online error reports
        from paint_data.models.estimator_file import EstimatorSpec, export_estimator

        export_estimator(model.estimator, out / "estimator.onnx",
                         EstimatorSpec(kind="mlp", history=model.estimator_history,
                                       produced_by=command))
    result = {"student": str(final), "config": dump_config(config),
              "produced_by": command, "phases": phases, "curve": curve,
              "estimator": "frozen" if config.estimator else (
                  "joint" if trains_estimator else "none")}
    (out / "metrics.json").write_text(json.dumps(result, indent=2))
    from paint_data.eval.plots import plot_loss_curve

    plot_loss_curve(curve, out / "curve.png", "distillation loss")
    return result
