"""The privileged teacher: PPO (rsl_rl's OnPolicyRunner) on the transport task.

The actor sees o_trans and the true (noisy) partner wrench, the critic the privileged state
(asymmetric actor-critic); both are MLPs (128, 128, 128) with observation normalisation. The
actor is first fitted to the ``admittance`` policy by behaviour cloning (a warm start: the
mapping v = F/40 is the right first guess), then PPO improves it on the paper's rewards over a
mixture of flat and rough terrain with payloads of 0-10 kg. The result is exported as a policy
file (``teacher.onnx``) that ``--policy teacher:PATH`` loads.
"""

from __future__ import annotations

import copy
import json
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from paint_data.errors import ConfigError
from paint_data.sim.env import EnvConfig
from paint_data.sim.rewards import RewardConfig
from paint_data.sim.terrain import TerrainConfig

__all__ = ["TeacherConfig", "train_teacher", "rsl_train_cfg", "export_teacher"]


@dataclass
class TeacherConfig:
    """A teacher training run.

    Attributes:
        out: run directory (TensorBoard logs, checkpoints, ``teacher.onnx``, curves).
        iterations: PPO iterations (each ``steps_per_env`` steps of every environment).
        envs: environments in total.
        rough_share: share of the environments on rough terrain (5 cm).
        history: H of the o_trans observation.
        episode_seconds: episode length (s).
        seed: seed of the environments and of torch.
        resume: continue from the newest checkpoint in ``out``.
        bc_steps: admittance steps per environment for the behaviour-cloning warm start
            (0 skips the warm start).
        bc_epochs: epochs of the warm start.
        steps_per_env: rollout length per iteration.
        learning_rate: PPO learning rate (adaptive schedule on the KL).
        init_std: initial action standard deviation (normalised units).
        entropy_coef: PPO entropy bonus.
        save_interval: iterations between checkpoints.
        force_tracking_weight: training weight of the force-tracking term (Table I: 2e-2).
        torque_tracking_weight: training weight of the torque-tracking term (Table I: 1e-2).
        termination_penalty: training penalty per termination (Table I: 50).
        arm_posture_weight: training weight of the arm posture penalty (Table I: -3e-3).
        payload_height_weight: training weight of the payload height penalty (Table I: -3e-3).
        privileged: the actor reads the true wrench (the teacher). False trains the paper's
            Pure RL baseline instead: the same PPO on o_trans alone, no wrench, no teacher, no
            behaviour-cloning warm start; it is exported as a proprioceptive ``student`` kind
            policy file ``pure_rl.onnx``.
        estimator: an intent estimator file: the paper's Force-Estimator baseline, PPO whose
            actor reads o_trans and this estimator's output instead of the true wrench (no
            teacher, no KL); exported with the estimator inside as a ``student`` kind file
            ``force_estimator.onnx``.

    Why the training weights differ from Table I: with the printed weights a fall costs -50
    while perfect force tracking earns 4e-4 per step, so PPO's advantages are all about not
    falling and tracking drifts (measured: the force-tracking term fell from 3.6e-4 to 3.0e-4
    per step over 1,500 iterations). Training on 1.0 / 0.5 / 5 keeps the same terms and
    signs with tracking as the main signal; evaluation always reports the paper's metrics.
    Posture and payload height keep their Table I weights by default. Measured trade-off: the
    shipped teacher (these defaults) tilts the payload by 16-18 degrees; weighting posture
    -0.5 and payload height -20 brought the tilt to 3-4 degrees but raised the 8 kg fall rate
    to 0.12-0.19 (runs of 3,000 iterations, 16 evaluation episodes per mass).
    """

    out: str
    iterations: int = 1000
    envs: int = 64
    rough_share: float = 0.25
    history: int = 8
    episode_seconds: float = 20.0
    seed: int = 0
    resume: bool = False
    bc_steps: int = 200
    bc_epochs: int = 40
    steps_per_env: int = 24
    learning_rate: float = 3e-4
    init_std: float = 0.15
    entropy_coef: float = 0.0
    save_interval: int = 100
    force_tracking_weight: float = 1.0
    torque_tracking_weight: float = 0.5
    termination_penalty: float = 5.0
    arm_posture_weight: float = -3.0e-3
    payload_height_weight: float = -3.0e-3
    privileged: bool = True
    estimator: str | None = None

    @property
    def policy_file(self) -> str:
        if self.estimator:
            return "force_estimator.onnx"
        return "teacher.onnx" if self.privileged else "pure_rl.onnx"

    @property
    def actor_groups(self) -> list[str]:
        if self.estimator:
            return ["policy", "estimated_wrench"]
        return ["policy", "wrench"] if self.privileged else ["policy"]

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise ConfigError(f"--iterations must be >= 1, got {self.iterations}")
        if self.envs < 1:
            raise ConfigError(f"--envs must be >= 1, got {self.envs}")
        if not 0.0 <= self.rough_share <= 1.0:
            raise ConfigError(f"rough_share must be in [0, 1], got {self.rough_share}")
        if self.history < 1:
            raise ConfigError(f"history H must be >= 1, got {self.history}")

    def env_configs(self) -> list[EnvConfig]:
        rough = int(round(self.envs * self.rough_share))
        flat = self.envs - rough
        rewards = RewardConfig(force_tracking=self.force_tracking_weight,
                               torque_tracking=self.torque_tracking_weight,
                               termination=-self.termination_penalty / 0.02,
                               arm_posture=self.arm_posture_weight,
                               payload_height=self.payload_height_weight)
        base = EnvConfig(history=self.history, episode_seconds=self.episode_seconds,
                         seed=self.seed, mass_range_kg=(0.0, 10.0), rewards=rewards)
        configs = []
        if flat:
            configs.append(replace(base, num_envs=flat))
        if rough:
            configs.append(replace(base, num_envs=rough, seed=self.seed + 1,
                                   terrain=TerrainConfig(kind="rough", rough_amplitude_m=0.05)))
        return configs


def rsl_train_cfg(config: TeacherConfig) -> dict:
    """The plain rsl_rl 5.x training dict for ``config``."""
    mlp = {"hidden_dims": [128, 128, 128], "activation": "elu", "obs_normalization": True}
    return {
        "num_steps_per_env": config.steps_per_env,
        "save_interval": config.save_interval,
        "obs_groups": {"actor": config.actor_groups, "critic": ["critic"]},
        "logger": "tensorboard",
        "multi_gpu": None,
        "check_for_nan": True,
        "algorithm": {"class_name": "PPO", "num_learning_epochs": 5, "num_mini_batches": 4,
                      "clip_param": 0.2, "gamma": 0.99, "lam": 0.95, "value_loss_coef": 1.0,
                      "entropy_coef": config.entropy_coef,
                      "learning_rate": config.learning_rate, "max_grad_norm": 1.0,
                      "schedule": "adaptive", "desired_kl": 0.01},
        "actor": {"class_name": "MLPModel", **mlp, "distribution_cfg": {
            "class_name": "GaussianDistribution", "init_std": config.init_std,
            "std_type": "log"}},
        "critic": {"class_name": "MLPModel", **mlp},
    }


def _behaviour_clone(runner, vec_env, config: TeacherConfig) -> float:
    """Fit the actor's mean to ``admittance`` on states the admittance policy visits."""
    import torch

    from paint_data.policies import make_policy

    actor = runner.alg.actor
    rng = np.random.default_rng(config.seed)
    observations, targets = [], []
    policies = [make_policy("admittance", env) for env in vec_env.envs]
    for _ in range(config.bc_steps):
        obs = vec_env.get_observations()
        target = np.concatenate([p.act(o) for p, o in zip(policies, vec_env.batch_observations)])
        observations.append(obs.clone())
        targets.append(torch.from_numpy(target.astype(np.float32)))
        noisy = np.clip(target + rng.normal(0.0, 0.1, target.shape), -1, 1)
        vec_env.step(torch.from_numpy(noisy))
    data = torch.cat(observations)
    labels = torch.cat(targets)
    actor.update_normalization(data)
    critic = runner.alg.critic
    critic.update_normalization(data)
    optimizer = torch.optim.Adam(actor.mlp.parameters(), lr=1e-3)
    generator = torch.Generator().manual_seed(config.seed)
    loss = torch.tensor(0.0)
    for _ in range(config.bc_epochs):
        order = torch.randperm(len(labels), generator=generator)
        for batch in order.split(512):
            prediction = actor(data[batch])
            loss = torch.nn.functional.mse_loss(prediction, labels[batch])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
    return float(loss.detach())


def _actor_module(actor, estimator_path: str | None = None):
    """The torch module a policy file is exported from: normaliser, MLP, constant std (and
    the estimator whose output replaces the wrench input, when given)."""
    import torch

    estimator = None
    if estimator_path:
        from paint_data.models.estimator_file import torch_estimator

        estimator = torch_estimator(estimator_path)
        width = estimator.in_mean.numel()  # the last H frames of o_trans

    class ActorModule(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.normalizer = copy.deepcopy(actor.obs_normalizer).eval()
            self.mlp = copy.deepcopy(actor.mlp).eval()
            dist = actor.distribution
            std = (dist.log_std_param.detach().exp() if dist.std_type == "log"
                   else dist.std_param.detach())
            self.register_buffer("std", std.clone())
            self.estimator = estimator

        def forward(self, policy, wrench=None):
            if self.estimator is not None:
                wrench = self.estimator(policy[:, -width:])
            inputs = policy if wrench is None else torch.cat([policy, wrench], dim=-1)
            mean = self.mlp(self.normalizer(inputs))
            return mean, self.std.expand_as(mean)

    return ActorModule()


def export_teacher(runner, path: str | Path, env_config: EnvConfig, produced_by: str,
                   metrics: dict | None = None, privileged: bool = True,
                   estimator: str | None = None) -> Path:
    """Write the runner's actor as a teacher policy file (a ``student`` kind file, reading
    o_trans only, when not ``privileged`` or when an ``estimator`` file replaces the wrench)."""
    from paint_data.policies.exported import PolicySpec, export_policy

    kind = "teacher" if privileged and not estimator else "student"
    spec = PolicySpec.for_env(env_config, kind, produced_by=produced_by, metrics=metrics or {})
    return export_policy(_actor_module(runner.alg.actor, estimator), path, spec)


def plot_learning_curve(log_dir: Path, path: Path) -> Path | None:
    """PNG of the mean episode return and each reward term over iterations."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from paint_data.eval.plots import plt

    accumulator = EventAccumulator(str(log_dir))
    accumulator.Reload()
    tags = accumulator.Tags().get("scalars", [])
    if "Train/mean_reward" not in tags:
        return None
    terms = [t for t in tags if "/reward/" in t]
    columns = 3
    rows = (len(terms) + 1 + columns - 1) // columns
    fig, axes = plt.subplots(rows, columns, figsize=(4 * columns, 2.8 * rows),
                             constrained_layout=True, squeeze=False)
    panels = [("Train/mean_reward", "mean episode return")] + [
        (t, t.split("/reward/")[-1] + " (per step)") for t in terms]
    for ax, (tag, title) in zip(axes.flat, panels):
        events = accumulator.Scalars(tag)
        ax.plot([e.step for e in events], [e.value for e in events], lw=1)
        ax.set(title=title, xlabel="iteration")
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _estimator(config: TeacherConfig):
    if not config.estimator:
        return None
    from paint_data.models.estimator_file import check_history, load_estimator

    estimator = load_estimator(config.estimator)
    check_history(estimator.history, config.history, config.estimator)
    return estimator


def train_teacher(config: TeacherConfig, command: str = "", progress=None) -> dict:
    """Train (or resume) a teacher; returns a summary with timings and file paths."""
    import torch
    from rsl_rl.runners import OnPolicyRunner

    from paint_data.sim.env import TransportEnv
    from paint_data.sim.vec_env import RslVecEnv

    torch.manual_seed(config.seed)
    torch.set_num_threads(1)
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    checkpoints = sorted(out.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))
    if config.resume and not checkpoints:
        raise ConfigError(f"nothing to resume: no model_*.pt in {out}")
    if not config.resume and checkpoints:
        raise ConfigError(f"{out} already holds a training run: pass --resume or another --out")
    (out / "teacher_config.json").write_text(json.dumps(asdict(config), indent=2))
    env_configs = config.env_configs()
    started = time.perf_counter()
    vec_env = RslVecEnv([TransportEnv(c) for c in env_configs], _estimator(config))
    runner = OnPolicyRunner(vec_env, rsl_train_cfg(config), log_dir=str(out), device="cpu")
    bc_loss = None
    if config.resume:
        runner.load(str(checkpoints[-1]))
    elif config.bc_steps > 0 and config.privileged:
        bc_loss = _behaviour_clone(runner, vec_env, config)
    bc_seconds = time.perf_counter() - started
    learn_started = time.perf_counter()
    runner.learn(config.iterations)
    learn_seconds = time.perf_counter() - learn_started
    env_steps = config.iterations * config.steps_per_env * vec_env.num_envs
    teacher = export_teacher(runner, out / config.policy_file, env_configs[0], command or
                             f"train_teacher({asdict(config)})", privileged=config.privileged,
                             estimator=config.estimator)
    curve = plot_learning_curve(out, out / "learning_curve.png")
    summary = {"out": str(out), "iterations": config.iterations, "env_steps": env_steps,
               "bc_loss": bc_loss, "bc_seconds": bc_seconds, "learn_seconds": learn_seconds,
               "env_steps_per_s": env_steps / learn_seconds,
               "total_seconds": time.perf_counter() - started, "teacher": str(teacher),
               "learning_curve": str(curve) if curve else None}
    (out / "train_summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def export_checkpoint(run_dir: str | Path, checkpoint: str | Path | None = None,
                      path: str | Path | None = None, produced_by: str | None = None) -> Path:
    """Export a checkpoint of the run in ``run_dir`` (default: the newest) as a policy file."""
    import torch
    from rsl_rl.runners import OnPolicyRunner

    from paint_data.sim.env import TransportEnv
    from paint_data.sim.vec_env import RslVecEnv

    run_dir = Path(run_dir)
    config = TeacherConfig(**{**json.loads((run_dir / "teacher_config.json").read_text()),
                              "envs": 2, "resume": True})
    if checkpoint is None:
        found = sorted(run_dir.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))
        if not found:
            raise ConfigError(f"no model_*.pt checkpoint in {run_dir}")
        checkpoint = found[-1]
    torch.set_num_threads(1)
    envs = [TransportEnv(c) for c in config.env_configs()]
    runner = OnPolicyRunner(RslVecEnv(envs, _estimator(config)), rsl_train_cfg(config),
                            log_dir=None, device="cpu")
    runner.load(str(checkpoint))
    stem = Path(config.policy_file).stem
    target = Path(path) if path else run_dir / f"{stem}_{Path(checkpoint).stem}.onnx"
    return export_teacher(runner, target, envs[0].config,
                          produced_by or f"export_checkpoint({checkpoint})",
                          privileged=config.privileged, estimator=config.estimator)
