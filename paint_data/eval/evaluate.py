"""Closed-loop evaluation: the paper's Table II metrics per payload mass for any policy.

For each mass the same episode seeds are used (episode i of ``seed``), so two policies
evaluated with the same arguments face identical partner intents, headings and noise.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

from paint_data.collect.video import render_episode
from paint_data.datasets.schema import QPOS_KEY
from paint_data.datasets.video import encode_mp4
from paint_data.errors import ConfigError
from paint_data.eval.metrics import (
    ESTIMATION_METRIC_NAMES,
    METRIC_NAMES,
    episode_metrics,
    episode_standard_errors,
    standard_errors,
)
from paint_data.eval.partner_metrics import PARTNER_METRIC_NAMES, partner_metrics
from paint_data.eval.rollout import team_rollout, team_trajectories_from_dataset
from paint_data.eval.team_metrics import TEAM_METRIC_NAMES, team_metrics, team_standard_errors
from paint_data.policies import make_policy
from paint_data.policies.estimated import estimator_label, with_estimator
from paint_data.policies.team import team_policy
from paint_data.sim.env import EnvConfig, TransportEnv
from paint_data.sim.render import RenderError, SceneRenderer
from paint_data.task import CONTROL_DT_S, EVAL_MASSES_KG, FPS, MASS_BIN_HALF_WIDTH_KG
from paint_data.validation import (
    MAX_ENVS,
    check_count,
    check_dataset_dir,
    check_mass,
    check_output_dir,
    check_seed,
)

__all__ = ["evaluate", "evaluate_dataset", "markdown_table", "mass_key", "write_clip",
           "scored_metrics"]

CLIP_FPS = 10  # frames per second of the report clips
CLIP_SECONDS = 8.0  # the first seconds of the episode

UNITS = {"lin_tracking_error": "m/s", "ang_tracking_error": "rad/s", "ee_force": "N",
         "ee_torque": "N·m", "ee_force_total": "N", "ee_torque_total": "N·m",
         "intent_alignment": "", "alignment_ceiling": "",
         "base_alignment": "", "fall_rate": "", "payload_tilt_deg": "deg",
         "force_est_error": "N", "torque_est_error": "N·m", "payload_alignment": "",
         "spacing_cov": "", "payload_tilt_p50_deg": "deg", "payload_tilt_p95_deg": "deg",
         "success_rate": "", "internal_force_share": "", "leader_force_mean_n": "N",
         "leader_force_p95_n": "N", "leader_impulse_n_s_per_m": "N·s/m",
         "path_deviation_m": "m", "sparc": "", "carrying_speed_p50_m_s": "m/s",
         "carrying_speed_moving_p50_m_s": "m/s"}


def mass_key(mass: float) -> str:
    """'2' for 2.0 kg, '2.5' for 2.5 kg."""
    return f"{mass:g}"


def scored_metrics(trajectories: list, dt: float, team: bool | None = None
                   ) -> tuple[dict, dict, list[dict] | None]:
    """(metrics, standard errors, per-robot metrics) of one rollout's per-robot trajectories.

    One robot: Table II's metrics (:func:`~paint_data.eval.metrics.episode_metrics`), no
    per-robot list. A team: Table II's metrics of each robot's own view (its received wrench)
    averaged over robots, with the team metrics (:mod:`paint_data.eval.team_metrics`) on top;
    the team's ``intent_alignment`` is the paper's team metric. ``team=True`` adds the team
    metrics for one robot too (None: for teams only).
    """
    if len(trajectories) == 1 and not team:
        traj = trajectories[0]
        return episode_metrics(traj, dt), episode_standard_errors(traj, dt), None
    per_robot = [episode_metrics(t, dt) for t in trajectories]
    robots_se = [episode_standard_errors(t, dt) for t in trajectories]
    with warnings.catch_warnings():  # a metric undefined for every robot stays NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        metrics = {name: float(np.nanmean([m[name] for m in per_robot]))
                   for name in per_robot[0]}
        errors = {name: float(np.nanmean([e[name] for e in robots_se]))
                  for name in robots_se[0]}
    metrics.update(team_metrics(trajectories, dt))
    errors.update(team_standard_errors(trajectories, dt))
    return metrics, errors, per_robot


def evaluate(policy: str | list[str], base: EnvConfig, masses=EVAL_MASSES_KG,
             episodes: int = 8,
             seed: int = 0, out: str | Path | None = None, progress=None,
             estimator: str | Path | None = None, estimator_mode: str = "drive",
             clip: bool = True, report_team: bool | None = None,
             report_partner: bool | None = None,
             latched_estimator: str | Path | None = None) -> dict:
    """Run ``episodes`` episodes per mass with ``policy``; return (and write) the metrics.

    ``policy`` is one policy name, or one per robot for a team (``base.robots`` > 1; each
    robot's copy sees only its own observation). A team's metrics are
    :func:`scored_metrics`'s, and ``per_robot`` holds each robot's Table II metrics per mass.

    With ``estimator`` (an estimator file) the policy sees the estimated wrench instead of the
    true one (``estimator_mode="drive"``; ``"observe"`` keeps the true wrench and only
    records the estimate) and the online estimation errors are reported too.
    ``latched_estimator`` (with the oscillation latch in ``base``) drives the rows the latch
    has tripped, and the latch watches its estimate (:class:`EstimatedIntentPolicy`).

    Returns ``{"policy": ..., "per_mass": {"2": {metric: value, ...}, ...}, "per_mass_se":
    {"2": {metric: standard error over episodes, ...}, ...}, ...}``.
    With ``out``, writes ``metrics.json``, ``metrics.md`` and ``episode_<mass>kg.png`` (episode
    0 of each mass: paths, tracking, true and estimated wrench) there, and with ``clip`` a short
    video ``clip.mp4`` of episode 0 at the last mass (:func:`write_clip`; skipped, with the
    reason in ``clip_error``, where no OpenGL back end is available). ``report_team=True``
    reports the team metrics for a single robot too (the scalability sweep compares them).
    With an emergent leader (``base.leader``; ``report_partner=True`` for any) the partner
    metrics (:mod:`paint_data.eval.partner_metrics`: leader effort, path deviation, SPARC) are
    added, and with ``out`` a trace figure ``partner_<mass>kg.png``.
    """
    check_count(episodes, "--episodes", 1, MAX_ENVS)
    check_seed(seed, "--seed")
    if not masses:
        raise ConfigError("--masses is empty: give at least one payload mass (kg)")
    for mass in masses:
        check_mass(mass, "--masses")
    if out is not None:
        check_output_dir(out)
    names = [policy] if isinstance(policy, str) else list(policy)
    policy = "+".join(names) if len(set(names)) > 1 else names[0]
    per_mass, per_mass_se, per_robot = {}, {}, {}
    for k, mass in enumerate(masses):
        config = replace(base, num_envs=episodes, auto_reset=False, mass_range_kg=None,
                         payload=replace(base.payload, mass_kg=mass), seed=seed)
        env = TransportEnv(config)
        actor = with_estimator(team_policy(names, env, make_policy), estimator, env,
                               estimator_mode, latched_estimator)
        keep = out is not None and clip and k == len(masses) - 1
        trajectories = team_rollout(env, actor, seed=seed,
                                    progress=None if progress is None else
                                    (lambda step, total, k=k: progress(k, step, total)),
                                    keep_frames=keep)
        traj = trajectories[0]
        key = mass_key(mass)
        per_mass[key], per_mass_se[key], robots = scored_metrics(trajectories, env.dt,
                                                                 report_team)
        partner = base.leader.emergent if report_partner is None else report_partner
        if partner:
            per_mass[key].update(partner_metrics(traj, env.dt))
            per_mass_se[key].update(_partner_errors(traj, env.dt))
        if robots is not None:
            per_robot[key] = robots
        if out is not None:
            from paint_data.eval.plots import plot_episode

            plot_episode(traj, Path(out) / f"episode_{mass_key(mass)}kg.png",
                         title=f"{policy}: episode 0, {mass:g} kg, ended by {traj.reason[0]}")
            if partner:
                from paint_data.eval.plots import plot_partner_episode

                plot_partner_episode(traj, Path(out) / f"partner_{mass_key(mass)}kg.png",
                                     title=f"{policy} with the {base.leader.kind} leader, "
                                           f"{mass:g} kg, episode 0")
            if len(trajectories) > 1:
                from paint_data.eval.plots import plot_team_paths

                plot_team_paths(trajectories, Path(out) / f"team_{mass_key(mass)}kg.png",
                                title=f"{policy}: {len(trajectories)} robots, "
                                      f"{base.payload.preset}, {mass:g} kg, episode 0, ended "
                                      f"by {traj.reason[0]}")
    name = policy if estimator is None else estimator_label(policy, estimator,
                                                            estimator_mode == "drive",
                                                            latched_estimator)
    result = {"policy": name, "per_mass": per_mass, "per_mass_se": per_mass_se,
              "episodes": episodes, "seed": seed,
              "estimator": None if estimator is None else str(estimator),
              "estimator_mode": None if estimator is None else estimator_mode,
              "latched_estimator": None if latched_estimator is None else
              str(latched_estimator),
              "terrain": base.terrain.kind, "profile": base.profile.name,
              "episode_seconds": base.episode_seconds, "payload": base.payload.preset,
              "partner": base.leader.kind,
              "robots": base.robots}
    if per_robot:
        result["per_robot"] = per_robot
    if out is not None and clip:
        try:
            result["clip"] = write_clip(env.model, traj.frames[0], float(traj.mass_kg[0]),
                                        Path(out) / "clip.mp4",
                                        camera="top" if base.robots > 1 else "follow")
        except RenderError as error:
            result["clip"], result["clip_error"] = None, str(error)
    if out is not None:
        write_result(result, out)
    return result


def _partner_errors(traj, dt: float) -> dict:
    """Standard errors over episodes of the partner metrics."""
    scores = [partner_metrics(traj, dt, episodes=[i]) for i in range(traj.alive.shape[1])]
    return standard_errors(scores, PARTNER_METRIC_NAMES)


def write_clip(model, frames: dict, mass_kg: float, path: Path, fps: int = CLIP_FPS,
               seconds: float = CLIP_SECONDS, size: tuple[int, int] = (240, 320),
               camera: str = "follow") -> dict:
    """A short H.264 clip of one recorded episode (its first ``seconds`` at ``fps``) for
    reports (``camera``: ``top`` for teams): ``{"path", "frames", "fps", "duration_s"}``."""
    renderer = SceneRenderer(model, size[1], size[0], camera)
    steps = min(len(frames[QPOS_KEY]), int(round(seconds * FPS)))
    images = render_episode(renderer, {k: v[:steps] for k, v in frames.items()}, mass_kg,
                            stride=FPS // fps)
    renderer.close()
    encode_mp4(images, path, fps)
    return {"path": path.name, "frames": int(len(images)), "fps": fps,
            "duration_s": len(images) / fps}


def evaluate_dataset(root: str | Path, masses=None, out: str | Path | None = None) -> dict:
    """Table II metrics recomputed from a collected dataset's recorded frames.

    The metrics are those of :func:`evaluate` (the same code on the same recorded features),
    except that each episode's last step is left out: its response, the state after the last
    step, is not stored in a dataset.

    Args:
        root: dataset directory.
        masses: group episodes whose payload mass lies within 1 kg of each of these (kg); None
            groups them by their recorded mass when the dataset holds at most 8 distinct
            masses (``collect --mass``), else into Table II's 2 / 4 / 8 kg bins.
        out: write ``metrics.json`` and ``metrics.md`` here.

    Returns ``{"policy", "dataset", "per_mass", "per_mass_se", "episodes_per_mass"}``.
    """
    from paint_data.datasets.loader import episode_metadata

    root = check_dataset_dir(root, "--from-dataset")
    if out is not None:
        check_output_dir(out)
    meta = episode_metadata(root)
    recorded = np.array([m.get("paint/payload_mass_kg", np.nan) for m in meta], dtype=float)
    groups = {}
    if masses is None and len(np.unique(recorded)) <= 8:
        for mass in np.unique(recorded):
            groups[mass_key(mass)] = np.flatnonzero(recorded == mass)
    else:
        for mass in (EVAL_MASSES_KG if masses is None else masses):
            groups[mass_key(mass)] = np.flatnonzero(
                np.abs(recorded - mass) <= MASS_BIN_HALF_WIDTH_KG)
    per_mass, per_mass_se, counts = {}, {}, {}
    for key, rows in groups.items():
        counts[key] = int(rows.size)
        if not rows.size:
            continue
        trajectories = team_trajectories_from_dataset(root, [meta[i]["episode_index"]
                                                             for i in rows])
        per_mass[key], per_mass_se[key], _ = scored_metrics(trajectories, CONTROL_DT_S)
    if not per_mass:
        raise ConfigError(f"no episode of {root} has a payload mass near {list(groups)} kg")
    policies = sorted({m.get("paint/policy", "?") for m in meta})
    result = {"policy": ",".join(policies), "dataset": str(root), "per_mass": per_mass,
              "per_mass_se": per_mass_se, "episodes_per_mass": counts}
    if out is not None:
        write_result(result, out)
    return result


def write_result(result: dict, out: str | Path) -> None:
    """Write ``metrics.json`` and ``metrics.md`` (Table II layout) of ``result`` to ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(result, indent=2))
    (out / "metrics.md").write_text(markdown_table([result]))


def markdown_table(results: list[dict]) -> str:
    """Table II layout: one row per metric, one column per policy, masses as a/b/c; each
    value with its standard error over episodes (``±``) where the result carries one."""
    masses = list(results[0]["per_mass"])
    header = "| metric (" + " / ".join(f"{m} kg" for m in masses) + ") | " + " | ".join(
        f"`{r['policy']}`" for r in results) + " |"
    lines = [header, "|---" * (len(results) + 1) + "|"]
    names = [*METRIC_NAMES] + [n for n in (*ESTIMATION_METRIC_NAMES, *TEAM_METRIC_NAMES,
                                           *PARTNER_METRIC_NAMES)
                               if n not in METRIC_NAMES
                               and all(n in r["per_mass"][masses[0]] for r in results)]
    for name in names:
        unit = f" ({UNITS[name]})" if UNITS[name] else ""
        cells = [" / ".join(_value(r, m, name) for m in masses) for r in results]
        lines.append(f"| {name}{unit} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _value(result: dict, mass: str, name: str) -> str:
    value = f"{result['per_mass'][mass][name]:.3f}"
    se = result.get("per_mass_se", {}).get(mass, {}).get(name)
    return value if se is None or se != se else f"{value} ± {se:.3f}"
