"""Saliency of the intent estimator (paper Sec. V-C): which joint channels it reads, and when
(the arm's six joints, or for a ``legs`` estimator the twelve leg joints, with each leg's
share: which legs carry Fx, Fy and tau_z).

Episodes run the ``sequential-steps`` schedule (rest, then a full-scale step in Fy, then Fx,
then tau_z). At every control step the estimator's Jacobian d beta_est / d o_trans is taken by
central differences through the estimator file (any estimator file works, none has to be
differentiable; the step is 1e-3 of each input's typical scale, far inside the MLP's linear
range). The paper's saliency is the gradient of the scalar mean of beta_est; we keep it and
the per-component Jacobians. Gradients are taken per standard deviation of each input (its
spread over the run), so positions (rad), velocities (rad/s) and commands compare on one
scale; the H frames of the window are folded per joint channel:

    saliency[t, group, joint] = sum over the window's frames of |d mean(beta) / d o|
    component_saliency[k, group, joint] = mean over the steps where component k is active of
                                          sum over frames |d beta_k / d o|

Lags: for each step of the schedule, the time from its onset until the estimate reaches half
(``response_lag_s``) of the step, and until the dominant joint's saliency first reaches half its
peak in that segment (``saliency_lag_s``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from paint_data.sim import spot_constants as spot
from paint_data.sim.embodiment import ARM, Embodiment
from paint_data.sim.env import EnvConfig, TransportEnv
from paint_data.sim.profiles import ProfileConfig
from paint_data.sim.scene import PayloadConfig
from paint_data.validation import MAX_ENVS, check_count, check_duration, check_mass, check_seed

__all__ = ["saliency_run", "jacobian", "GROUPS", "JOINTS", "COMPONENTS", "PAPER_OBSERVATIONS",
           "joint_names"]

GROUPS = ("position", "velocity", "action")
COMPONENTS = ("fx", "fy", "tz")
STEP_ORDER = ((1, "fy"), (0, "fx"), (2, "tz"))  # schedule order: Fy, then Fx, then tau_z
SALIENCY_MIN_SECONDS = 3.0  # s: the rest and three steps of one sequential-steps schedule
PAPER_OBSERVATIONS = {
    "fy": "shoulder rotation joint (sh0)",
    "fx": "shoulder, elbow and wrist flexion joints (sh1, el0, wr0)",
    "tz": "combinatorial, led by the forearm rotation joint (el1)",
    "lag": "a short, consistent temporal lag before salient responses emerge",
}


def jacobian(estimator, o_trans: np.ndarray, relative_step: float = 1e-3,
             scale: np.ndarray | None = None) -> np.ndarray:
    """(n, 3, D) central-difference Jacobian of the estimator at (n, D) flattened windows."""
    n, d = o_trans.shape
    scale = np.maximum(np.abs(o_trans).mean(axis=0), 1e-2) if scale is None else scale
    step = relative_step * scale  # (D,)
    eye = np.eye(d) * step
    plus = (o_trans[:, None, :] + eye[None]).reshape(-1, d)
    minus = (o_trans[:, None, :] - eye[None]).reshape(-1, d)
    delta = estimator.predict_flat(plus) - estimator.predict_flat(minus)  # (n*D, 3)
    return (delta.reshape(n, d, 3) / (2 * step)[None, :, None]).transpose(0, 2, 1)


def joint_names(body: Embodiment) -> tuple[str, ...]:
    """The joint labels of an embodiment's o_trans channels (``sh0`` ..., ``fl_hx`` ...)."""
    return tuple(j.removeprefix("arm_") for j in body.proprio_joints)


JOINTS = joint_names(ARM)  # the arm's joint labels (sh0 ... wr1)


def _fold(jac: np.ndarray, history: int, body: Embodiment = ARM) -> np.ndarray:
    """(..., D = H * frame_dim) |gradient| summed over the window's frames -> (..., 3 groups,
    J joints)."""
    frames = np.abs(jac).reshape(*jac.shape[:-1], history, body.frame_dim).sum(axis=-2)
    return frames.reshape(*jac.shape[:-1], 3, body.frame_dim // 3)


def saliency_run(estimator, policy: str = "admittance", episodes: int = 8,
                 mass_kg: float = 4.0, episode_seconds: float = 12.0, seed: int = 0,
                 estimator_mode: str = "observe", base: EnvConfig | None = None) -> dict:
    """Run sequential-steps episodes, return saliency maps, dominant joints and lags.

    Returns a dict with numpy arrays ``time_s`` (T,), ``wrench`` (T, n, 3), ``estimate``
    (T, n, 3), ``saliency`` (T, 3 groups, 6 joints; mean over episodes), ``component``
    (3 components, 3 groups, 6 joints) and the JSON-ready ``summary``.
    """
    from paint_data.eval.rollout import rollout
    from paint_data.policies import make_policy
    from paint_data.policies.estimated import EstimatedIntentPolicy, check_mode

    check_mode(estimator_mode)
    check_count(episodes, "--episodes", 1, MAX_ENVS)
    check_mass(mass_kg, "--mass")
    check_duration(episode_seconds, "--episode-seconds", minimum=SALIENCY_MIN_SECONDS)
    check_seed(seed, "--seed")
    h = estimator.history
    body = estimator.embodiment
    base = replace(base or EnvConfig(), embodiment=body.name)
    config = replace(base, num_envs=episodes, auto_reset=False, mass_range_kg=None,
                     payload=PayloadConfig(preset=base.payload.preset, mass_kg=mass_kg),
                     episode_seconds=episode_seconds, history=max(h, base.history),
                     profile=ProfileConfig(**{**vars(base.profile), "name": "sequential-steps"}),
                     seed=seed)
    env = TransportEnv(config)
    windows = []

    class Recording(EstimatedIntentPolicy):
        def _estimated_obs(self, obs):
            windows.append(env.embodiment.last_frames(obs["policy"], h).astype(np.float64))
            return super()._estimated_obs(obs)

    actor = Recording(make_policy(policy, env), estimator, env,
                      drive=estimator_mode == "drive")
    traj = rollout(env, actor, seed=seed)
    o_trans = np.stack(windows)  # (T, n, D)
    t_steps, n, d = o_trans.shape
    flat = o_trans.reshape(-1, d)
    scale = np.maximum(np.abs(flat).mean(axis=0), 1e-2)
    spread = np.maximum(flat.std(axis=0), 1e-6)
    jac = jacobian(estimator, flat, scale=scale).reshape(t_steps, n, 3, d) * spread
    alive = traj.alive[..., None, None]
    mean_grad = jac.mean(axis=2)  # d mean(beta) / d o, (T, n, D)
    saliency = (_fold(mean_grad, h, body) * alive).sum(axis=1) / np.maximum(alive.sum(axis=1),
                                                                              1)
    per_component = _fold(jac, h, body)  # (T, n, 3 comps, 3 groups, J joints)

    wrench, estimate = traj.wrench, traj.estimated_wrench
    active = np.abs(wrench) > 1e-6  # (T, n, 3): component k is being applied
    component = np.zeros((3, 3, body.frame_dim // 3))
    for k in range(3):
        rows = active[..., k] & traj.alive
        if rows.any():
            component[k] = per_component[rows][:, k].mean(axis=0)
    summary = _summary(traj, wrench, estimate, saliency, component, env.dt, joint_names(body),
                       per_leg=body.proprio_joints == spot.LEG_JOINTS)
    return {"time_s": traj.time_s, "wrench": wrench, "estimate": estimate,
            "saliency": saliency, "component": component, "summary": summary,
            "config": {"policy": policy, "episodes": episodes, "mass_kg": mass_kg,
                       "episode_seconds": episode_seconds, "seed": seed, "history": h,
                       "estimator_mode": estimator_mode, "embodiment": body.name,
                       "joints": list(joint_names(body))}}


def _summary(traj, wrench, estimate, saliency, component, dt, joints=JOINTS,
             per_leg: bool = False) -> dict:
    ranking = {}
    for k, name in enumerate(COMPONENTS):
        position = component[k, 0]
        order = np.argsort(position)[::-1]
        share = position / max(position.sum(), 1e-12)
        ranking[name] = {"joints_by_position_saliency": [joints[j] for j in order],
                         "share": {joints[j]: float(share[j]) for j in order},
                         "group_totals": {g: float(component[k, i].sum())
                                          for i, g in enumerate(GROUPS)}}
        if per_leg:  # each leg's share of all three input groups
            per_joint = component[k].sum(axis=0)
            legs = {}
            for j, joint in enumerate(joints):
                legs[joint.split("_")[0]] = legs.get(joint.split("_")[0], 0.0) + per_joint[j]
            total = max(sum(legs.values()), 1e-12)
            ranking[name]["leg_share"] = {leg: float(v / total) for leg, v in legs.items()}
    lags = {}
    total = saliency[:, 0].sum(axis=1)  # position saliency over joints, (T,)
    for axis, name in STEP_ORDER:
        applied = wrench[..., axis]  # (T, n)
        onset = ((np.abs(np.diff(applied, axis=0)) > 1e-6) & (np.abs(applied[1:]) > 0)
                 & (np.abs(applied[:-1]) < 1e-6))  # (T-1, n): the step leaves zero here
        response, saliency_lag = [], None
        for env_i in range(wrench.shape[1]):
            onsets = np.flatnonzero(onset[:, env_i])
            if not onsets.size or not traj.alive[onsets[0], env_i]:
                continue
            start = onsets[0]
            target = wrench[min(start + int(1.0 / dt), len(wrench) - 1), env_i, axis]
            after = estimate[start:, env_i, axis] * np.sign(target)
            reached = np.flatnonzero(after >= 0.5 * abs(target))
            if reached.size:
                response.append(reached[0] * dt)
        onset_all = np.flatnonzero(onset.any(axis=1))
        if onset_all.size:
            start = onset_all[0]
            segment = total[start:start + int(2.0 / dt)]
            baseline = total[max(start - int(0.5 / dt), 0):start].mean()
            peak = segment.max()
            rise = np.flatnonzero(segment - baseline >= 0.5 * (peak - baseline))
            if rise.size:
                saliency_lag = rise[0] * dt
        lags[name] = {"response_lag_s": float(np.median(response)) if response else None,
                      "saliency_lag_s": saliency_lag}
    return {"dominant": ranking, "lags": lags, "paper": PAPER_OBSERVATIONS}


def plot_saliency(result: dict, path) -> None:
    """Heatmaps joint x time of position / velocity / action saliency under the wrench trace."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result["time_s"]
    fig, axes = plt.subplots(4, 1, figsize=(10, 8.5), sharex=True,
                             gridspec_kw={"height_ratios": [1.2, 1, 1, 1]})
    w, e = result["wrench"][:, 0], result["estimate"][:, 0]
    for k, (name, colour) in enumerate(zip(("Fx (N)", "Fy (N)", "τz (N·m) ×4"),
                                           ("C0", "C1", "C2"))):
        factor = 4.0 if k == 2 else 1.0
        axes[0].plot(t, w[:, k] * factor, color=colour, label=f"true {name}")
        axes[0].plot(t, e[:, k] * factor, color=colour, ls="--", lw=1, label=f"estimated {name}")
    axes[0].legend(ncol=3, fontsize=7, loc="upper right")
    axes[0].set_ylabel("intent (episode 0)")
    for row, group in enumerate(GROUPS):
        ax = axes[row + 1]
        image = result["saliency"][:, row].T
        joints = result["config"].get("joints", JOINTS)
        mesh = ax.imshow(image, aspect="auto", origin="lower", cmap="magma",
                         extent=(t[0], t[-1] + (t[1] - t[0]), -0.5, len(joints) - 0.5))
        ax.set_yticks(range(len(joints)), joints, fontsize=6 if len(joints) > 6 else None)
        ax.set_ylabel(f"{group}")
        fig.colorbar(mesh, ax=ax, pad=0.01, label="|∂ mean β / ∂ o|")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Estimator saliency over a sequential-steps schedule (Fy, then Fx, then τz), "
                 f"mean over {result['config']['episodes']} episodes")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_components(result: dict, path) -> None:
    """Per wrench component: position saliency of each joint while that component acts."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2), sharey=False)
    for k, name in enumerate(("Fx", "Fy", "τz")):
        values = result["component"][k, 0]
        axes[k].bar(result["config"].get("joints", JOINTS), values / max(values.sum(), 1e-12),
                    color=f"C{k}")
        axes[k].set_title(f"{name}: share of position saliency")
        axes[k].tick_params(axis="x", rotation=45)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _ms(seconds: float | None) -> str:
    return "—" if seconds is None else f"{seconds * 1000:.0f} ms"


def markdown(summary: dict) -> str:
    lines = ["| component | dominant joints (position saliency share) | lag: estimate at 50 % "
             "| lag: saliency at 50 % | paper |", "|---|---|---|---|---|"]
    for _, name in STEP_ORDER:
        dom = summary["dominant"][name]
        joints = ", ".join(f"{j} {dom['share'][j]:.0%}"
                           for j in dom["joints_by_position_saliency"][:3])
        lag = summary["lags"][name]
        lines.append(f"| {name} | {joints} | {_ms(lag['response_lag_s'])} | "
                     f"{_ms(lag['saliency_lag_s'])} | {summary['paper'][name]} |")
    groups = {g: sum(summary["dominant"][c]["group_totals"][g] for c in COMPONENTS)
              for g in GROUPS}
    total = sum(groups.values())
    lines += ["", "Saliency by input group (all components): " + ", ".join(
        f"{g} {v / total:.0%}" for g, v in groups.items()) + " (paper: velocity and action "
              "inputs were less salient than positions).", "",
              f"Paper on timing: {summary['paper']['lag']}."]
    if "leg_share" in summary["dominant"]["fx"]:
        lines += ["", "| component | each leg's share of the saliency (all input groups) |",
                  "|---|---|"]
        for _, name in STEP_ORDER:
            shares = summary["dominant"][name]["leg_share"]
            lines.append(f"| {name} | " + ", ".join(
                f"{leg} {v:.0%}" for leg, v in sorted(shares.items(), key=lambda kv: -kv[1]))
                + " |")
    return "\n".join(lines) + "\n"
