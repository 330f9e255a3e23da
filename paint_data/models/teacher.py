"""The privileged teacher: PPO (rsl_rl's OnPolicyRunner) on the transport task.

The actor sees o_trans and the true (noisy) partner wrench, the critic the privileged state
(asymmetric actor-critic); both are MLPs (128, 128, 128) with observation normalisation. The
actor is first fitted to the ``admittance`` policy by behaviour cloning (a warm start: the
mapping v = F/40 is the right first guess), then PPO improves it on the paper's rewards over a
mixture of flat and rough terrain with payloads of 0-10 kg. The result is exported as a policy
file (``teacher.onnx``) that ``--policy teacher:PATH`` loads.

This module is the runner (train, resume, export); the pieces it runs live beside it:

    models/teacher_config.py       TeacherConfig, its environments, the rsl_rl training dict
    models/behaviour_cloning.py    the admittance warm start
    models/actor_init.py           the start from a teacher file (--init-teacher)
    models/learning_curve.py       the learning curve from the TensorBoard logs
    networks/policy_module.py      ExportedActor, the module a policy file is exported from
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, replace
from pathlib import Path

import torch
from rsl_rl.runners import OnPolicyRunner

from paint_data.config import CONFIG_FILE_NAME, from_dict, write_config
from paint_data.errors import ConfigError
from paint_data.formats.estimator_file import (
    checked_estimator_spec,
    load_estimator,
    torch_estimator,
)
from paint_data.formats.policy_file import (
    LATCH_INPUT,
    PolicySpec,
    checked_spec,
    export_policy,
    file_sha256,
)
from paint_data.models.actor_init import (
    actor_from_policy_file,
    learn_with_critic_warmup,
    zero_actions,
)
from paint_data.models.behaviour_cloning import behaviour_clone
from paint_data.models.learning_curve import plot_learning_curve
from paint_data.models.online_estimator import OnlineEstimator
from paint_data.models.policy_kl import TeacherKLLoss
from paint_data.models.teacher_config import TeacherConfig, rsl_train_cfg
from paint_data.networks.policy_module import ExportedActor
from paint_data.policies.exported import ExportedPolicy
from paint_data.provenance import inside_reproduce_stage
from paint_data.sim.embodiment import check_history_fits, get_embodiment
from paint_data.sim.env import EnvConfig, TransportEnv
from paint_data.sim.vec_env import MARK_GROUP, RslVecEnv
from paint_data.threads import on_torch_threads, set_torch_threads, torch_threads

__all__ = ["train_teacher", "build_runner", "export_teacher", "export_checkpoint",
           "checkpoints", "load_run_estimator", "run_estimator_file", "consolidate_estimator",
           "ONLINE_ESTIMATOR_FILE"]


def export_teacher(runner, path: str | Path, env_config: EnvConfig, produced_by: str,
                   metrics: dict | None = None, privileged: bool = True,
                   estimator: str | None = None) -> Path:
    """Write the runner's actor as a teacher policy file (a ``student`` kind file, reading
    o_trans only, when not ``privileged`` or when an ``estimator`` file replaces the wrench;
    its spec's metrics then name the embedded file, ``estimator`` and ``estimator_sha256``)."""
    kind = "teacher" if privileged and not estimator else "student"
    metrics = dict(metrics or {})
    if estimator:
        metrics.update(estimator=str(estimator), estimator_sha256=file_sha256(estimator))
    spec = PolicySpec.for_env(env_config, kind, produced_by=produced_by, metrics=metrics)
    module = ExportedActor(runner.alg.actor, torch_estimator(estimator) if estimator else None)
    return export_policy(module, path, spec)


ONLINE_ESTIMATOR_FILE = "estimator_online.onnx"
START_FILE = "start.onnx"  # the run's start, the anchor of ``init_kl_weight``
SUMMARY_FILE = "train_summary.json"  # written when a run finishes


def run_estimator_file(config: TeacherConfig) -> str | None:
    """The estimator file the run's policy embeds: ``config.estimator``, or for an in-loop
    estimator the one the run trained (``estimator_online.onnx`` in ``out``) once written."""
    trained = Path(config.out) / ONLINE_ESTIMATOR_FILE
    if config.estimator_online and trained.exists():
        return str(trained)
    return config.estimator


def load_run_estimator(config: TeacherConfig):
    """The estimator whose output the run's actor reads instead of the wrench (checked to fit
    the run's H): an :class:`OnlineEstimator` when it trains in the loop (resuming from the
    run's own file), or None when the run reads the true wrench or none."""
    path = run_estimator_file(config)
    if not path:
        return None
    estimator = (OnlineEstimator(path, update_every=config.steps_per_env, seed=config.seed)
                 if config.estimator_online else load_estimator(path))
    check_history_fits(estimator.history, config.history, f"estimator {path}")
    return estimator


def build_runner(config: TeacherConfig, log_dir: str | None) -> OnPolicyRunner:
    """The run's rsl_rl runner: its environments step on ``config.threads`` threads, torch
    runs the rollouts on one thread and PPO's updates on ``config.threads``."""
    set_torch_threads(1)
    vec_env = RslVecEnv([TransportEnv(c) for c in config.env_configs()],
                        load_run_estimator(config), config.kl_anchored_batches())
    runner = OnPolicyRunner(vec_env, rsl_train_cfg(config), log_dir=log_dir, device="cpu")
    runner.alg.update = on_torch_threads(runner.alg.update, config.threads)
    return runner


def _check_init_teacher(path: str, env_config: EnvConfig,
                        name: str = "--init-teacher") -> PolicySpec:
    spec = checked_spec(path, "teacher", env_config)
    if spec.history != env_config.history:
        raise ConfigError(f"{name} {path} reads H = {spec.history}, this run "
                          f"H = {env_config.history}: pass --history {spec.history}")
    return spec


def checkpoints(run_dir: str | Path) -> list[Path]:
    """The run's rsl_rl checkpoints ``model_<iteration>.pt``, oldest first (by iteration)."""
    return sorted(Path(run_dir).glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))


def train_teacher(config: TeacherConfig, command: str = "", progress=None) -> dict:
    """Train (or resume) a teacher; returns a summary with timings and file paths."""
    torch.manual_seed(config.seed)
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    saved = checkpoints(out)
    if config.resume and not saved:
        raise ConfigError(f"nothing to resume: no model_*.pt in {out}")
    if not config.resume and saved and not (out / SUMMARY_FILE).exists() \
            and inside_reproduce_stage(out):
        _discard_unfinished_run(out, saved)
        saved = []
    if not config.resume and saved:
        raise ConfigError(f"{out} already holds a training run: pass --resume or another --out")
    env_configs = config.env_configs()
    init_spec = None
    if config.init_teacher and not config.resume:
        init_spec = _check_init_teacher(config.init_teacher, env_configs[0])
    if config.init_kl_anchor:
        _check_init_teacher(config.init_kl_anchor, env_configs[0], "init_kl_anchor")
    (out / "teacher_config.json").write_text(json.dumps(asdict(config), indent=2))
    write_config(out / CONFIG_FILE_NAME, replace(config, resume=False),
                 header=f"resolved config of: {command or 'train_teacher'}")
    started = time.perf_counter()
    runner = build_runner(config, str(out))
    vec_env = runner.env
    bc_loss = None
    if config.resume:
        runner.load(str(saved[-1]))
        if config.init_teacher:  # the normaliser's frozen state is not in the checkpoint
            runner.alg.actor.obs_normalizer.until = 0
    elif config.init_teacher:
        # a run that reads wrench_latched from a file that does not: the input added at 0
        new_inputs = int(LATCH_INPUT in config.actor_groups
                         and LATCH_INPUT not in init_spec.inputs)
        actor_from_policy_file(runner.alg.actor, config.init_teacher, new_inputs=new_inputs)
        zero_actions(runner.alg.actor, [3 + j for j in config.init_default_arm_joints])
        if config.init_kl_weight and not config.init_kl_anchor:
            export_teacher(runner, out / START_FILE, env_configs[0],
                           f"the start of {command or config.out}")
    elif config.bc_steps > 0 and config.privileged:
        with torch_threads(config.threads):
            bc_loss = behaviour_clone(runner, vec_env, config.bc_steps, config.bc_epochs,
                                      config.seed)
    if config.init_kl_weight:  # resumed runs keep their anchor
        runner.alg.symmetry = TeacherKLLoss(
            ExportedPolicy(config.init_kl_anchor or out / START_FILE, vec_env.envs[0],
                           kind="teacher"),
            config.init_kl_weight,
            {"unled": MARK_GROUP, "open": LATCH_INPUT}.get(config.init_kl_scope),
            invert_mask=config.init_kl_scope == "open")
    bc_seconds = time.perf_counter() - started
    learn_started = time.perf_counter()
    learn_with_critic_warmup(runner, config.iterations,
                             0 if config.resume else config.warmup_iterations,
                             config.learning_rate)
    learn_seconds = time.perf_counter() - learn_started
    consolidation = None
    if config.estimator_online:
        if config.consolidation_updates:
            consolidation = consolidate_estimator(runner, config.consolidation_steps,
                                                  config.consolidation_updates)
        vec_env.estimator.export(out / ONLINE_ESTIMATOR_FILE, f"{command} (in-loop estimator)")
    env_steps = config.iterations * config.steps_per_env * vec_env.num_envs
    teacher = export_teacher(runner, out / config.policy_file, env_configs[0], command or
                             f"train_teacher({asdict(config)})", privileged=config.privileged,
                             estimator=run_estimator_file(config))
    curve = plot_learning_curve(out, out / "learning_curve.png")
    summary = {"out": str(out), "iterations": config.iterations, "env_steps": env_steps,
               "bc_loss": bc_loss, "bc_seconds": bc_seconds, "learn_seconds": learn_seconds,
               "env_steps_per_s": env_steps / learn_seconds, "threads": config.threads,
               "total_seconds": time.perf_counter() - started, "teacher": str(teacher),
               "learning_curve": str(curve) if curve else None,
               "estimator": run_estimator_file(config), "consolidation": consolidation}
    (out / SUMMARY_FILE).write_text(json.dumps(summary, indent=2))
    return summary


def _discard_unfinished_run(out: Path, saved: list[Path]) -> None:
    """Delete the checkpoints and TensorBoard events of a run killed before it finished (no
    summary), so that it starts again from iteration 0 and ends where an uninterrupted run
    ends; resuming from its last checkpoint would not (the environments, the random state and
    an in-loop estimator are not in a checkpoint). Only inside a ``paint-data reproduce``
    stage, whose directory the reproduction owns; elsewhere a user's run is refused instead."""
    print(f"{out}: an unfinished training run (killed at {saved[-1].name}) starts again from "
          "iteration 0", flush=True)
    for path in [*saved, *out.glob("events.out.tfevents.*")]:
        path.unlink()


def consolidate_estimator(runner, steps: int, gradient_steps: int) -> dict:
    """Run the final policy (mean actions) ``steps`` steps, its windows on flat ground filling
    a fresh buffer of the in-loop estimator (no updates meanwhile), then fit the estimator to
    them (``OnlineEstimator.consolidate``).

    Flat only: the estimator serves on flat ground (Table II), and rough-ground windows, whose
    wrench the terrain's bumps blur, would take a share of its fit there."""
    vec_env, started = runner.env, time.perf_counter()
    estimator = vec_env.estimator
    policy = runner.get_inference_policy()
    flat = {k for k, env in enumerate(vec_env.envs) if env.config.terrain.kind == "flat"}
    estimator.reset_buffer(steps * sum(vec_env.envs[k].n for k in flat))
    estimator.updating, vec_env.observed_batches = False, flat
    obs = vec_env.get_observations()
    with torch.inference_mode():
        for _ in range(steps):
            obs = vec_env.step(policy(obs))[0]
    estimator.updating, vec_env.observed_batches = True, None
    before = estimator.buffer_loss()
    loss = estimator.consolidate(gradient_steps)
    return {"steps": steps, "gradient_steps": gradient_steps, "loss_before": before,
            "loss_after": loss, "seconds": time.perf_counter() - started}


def export_checkpoint(run_dir: str | Path, checkpoint: str | Path | None = None,
                      path: str | Path | None = None, produced_by: str | None = None,
                      estimator: str | Path | None = None) -> Path:
    """Export a checkpoint of the run in ``run_dir`` (default: the newest) as a policy file.

    ``estimator``: an estimator file to embed instead of the run's own (a run that reads an
    estimate; e.g. one refitted on the policy's rollouts after PPO)."""
    run_dir = Path(run_dir)
    config = from_dict(TeacherConfig, {
        **json.loads((run_dir / "teacher_config.json").read_text()), "envs": 2, "resume": True})
    if checkpoint is None:
        found = checkpoints(run_dir)
        if not found:
            raise ConfigError(f"no model_*.pt checkpoint in {run_dir}")
        checkpoint = found[-1]
    if estimator:
        checked_estimator_spec(estimator, config.history, get_embodiment(config.embodiment))
    torch.set_num_threads(1)
    envs = [TransportEnv(c) for c in config.env_configs()]
    runner = OnPolicyRunner(RslVecEnv(envs, load_run_estimator(config)), rsl_train_cfg(config),
                            log_dir=None, device="cpu")
    runner.load(str(checkpoint))
    stem = Path(config.policy_file).stem
    target = Path(path) if path else run_dir / f"{stem}_{Path(checkpoint).stem}.onnx"
    return export_teacher(runner, target, envs[0].config,
                          produced_by or f"export_checkpoint({checkpoint})",
                          privileged=config.privileged,
                          estimator=str(estimator) if estimator else run_estimator_file(config))
