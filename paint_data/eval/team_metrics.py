"""Team metrics (the paper's multi-robot figures) from per-robot trajectories.

Each robot's view (:func:`paint_data.eval.rollout.team_rollout`) is a single-robot
:class:`~paint_data.eval.rollout.Trajectory` whose ``wrench`` is the wrench that robot
received through its own grasp; the leader's intent is in ``leader_wrench`` (world frame).
Averages run over the steps an episode was alive; SI units.

    intent_alignment     mean over robots of cos(F_leader,xy, v_ee,xy), world frame, on the
                         steps where ||F_leader,xy|| >= 5 N (the paper's metric; for one robot
                         it equals Table II's intent_alignment)
    payload_alignment    mean cos(F_leader,xy, v_payload,xy) on the same steps (the payload
                         velocity from its recorded positions, central differences)
    spacing_cov          for every pair of robots, std / mean over the episode of their
                         base-to-base planar distance; averaged over pairs and episodes
                         (undefined for one robot)
    payload_tilt_deg     mean payload tilt from level (deg), with its median and 95th
                         percentile over alive steps (payload_tilt_p50_deg, _p95_deg)
    internal_force_share mean over steps of 1 - ||sum_k f_k|| / sum_k ||f_k||, with f_k the
                         planar force robot k's gripper exerts on the payload (world): 0 when
                         every robot pushes the same way, 1 when the robots' forces cancel
                         (they squeeze or pull the payload against each other); 0 for one robot
    success_rate         share of episodes that ran to their end (no fall, drop or
                         instability)
    falls_per_robot      per robot, the share of episodes it fell in

Each robot's Table II metrics against its own received wrench are
:func:`~paint_data.eval.metrics.episode_metrics` of its trajectory
(:func:`paint_data.eval.evaluate.scored_metrics` averages them over the team).
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from paint_data.eval.metrics import standard_errors
from paint_data.eval.rollout import Trajectory
from paint_data.task import CONTROL_DT_S, MIN_ALIGNMENT_FORCE_N

__all__ = ["team_metrics", "team_standard_errors", "TEAM_METRIC_NAMES"]

TEAM_METRIC_NAMES = ("intent_alignment", "payload_alignment", "spacing_cov",
                     "payload_tilt_deg", "payload_tilt_p50_deg", "payload_tilt_p95_deg",
                     "internal_force_share", "success_rate")


def _cosine(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1)
    return np.sum(a * b, axis=-1) / np.maximum(norms, 1e-9)


def _mean(values: np.ndarray, mask: np.ndarray) -> float:
    return float(values[mask].mean()) if mask.any() else float("nan")


def _payload_velocity(traj: Trajectory, dt: float) -> np.ndarray:
    """(T, n, 2) payload planar velocity (m/s) from its positions after each step."""
    return np.gradient(traj.payload_xy, dt, axis=0) if len(traj.time_s) > 1 else np.zeros_like(
        traj.payload_xy)


def team_metrics(robots: list[Trajectory], dt: float = CONTROL_DT_S,
                 min_force_n: float = MIN_ALIGNMENT_FORCE_N,
                 episodes: np.ndarray | None = None) -> dict:
    """The team metrics (module docstring) over episodes ``episodes`` (all when None).

    Args:
        robots: per robot, its trajectory (from one team rollout or dataset, same episodes).
        dt: control period (s).
        min_force_n: the leader force below which a step is left out of the alignments (N).
        episodes: indices of the episodes to score.
    """
    lead = robots[0]
    if lead.leader_wrench is None or lead.ee_velocity_world is None:
        raise ValueError("team metrics need the leader's wrench (observation.leader.wrench)")
    select = np.arange(lead.alive.shape[1]) if episodes is None else np.asarray(episodes)
    alive = lead.alive[:, select]
    force = lead.leader_wrench[:, select, :2]
    pushed = alive & (np.linalg.norm(force, axis=-1) >= min_force_n)
    ee_alignment = np.mean([_cosine(force, r.ee_velocity_world[:, select, :2]) for r in robots],
                           axis=0)
    payload_alignment = _cosine(force, _payload_velocity(lead, dt)[:, select])
    tilt = lead.payload_tilt_deg[:, select]
    reasons = [lead.reason[i] for i in select]
    metrics = {
        "intent_alignment": _mean(ee_alignment, pushed),
        "payload_alignment": _mean(payload_alignment, pushed),
        "spacing_cov": _spacing_cov(robots, select, alive),
        "payload_tilt_deg": _mean(tilt, alive),
        "payload_tilt_p50_deg": float(np.percentile(tilt[alive], 50)) if alive.any() else
        float("nan"),
        "payload_tilt_p95_deg": float(np.percentile(tilt[alive], 95)) if alive.any() else
        float("nan"),
        "internal_force_share": _mean(_internal_share(robots, select), alive),
        "success_rate": float(np.mean([r == "timeout" for r in reasons])),
        "falls_per_robot": [float(np.mean(r.robot_fell[select])) if r.robot_fell is not None
                            else float("nan") for r in robots],
    }
    return metrics


def _internal_share(robots: list[Trajectory], select: np.ndarray) -> np.ndarray:
    """(T, n) share of the robots' planar grasp forces that cancel within the team."""
    forces = np.stack([r.ee_force[:, select, :2] for r in robots])  # (R, T, n, 2)
    total = np.linalg.norm(forces, axis=-1).sum(axis=0)
    net = np.linalg.norm(forces.sum(axis=0), axis=-1)
    return np.where(total > 1e-9, 1.0 - net / np.maximum(total, 1e-9), 0.0)


def _spacing_cov(robots: list[Trajectory], select: np.ndarray, alive: np.ndarray) -> float:
    if len(robots) < 2:
        return float("nan")
    covs = []
    for a, b in combinations(robots, 2):
        distance = np.linalg.norm(a.base_xy[:, select] - b.base_xy[:, select], axis=-1)
        for j in range(len(select)):
            d = distance[alive[:, j], j]
            if d.size > 1 and d.mean() > 0:
                covs.append(d.std() / d.mean())
    return float(np.mean(covs)) if covs else float("nan")


def team_standard_errors(robots: list[Trajectory], dt: float = CONTROL_DT_S, **kwargs) -> dict:
    """Standard error over episodes of each scalar :func:`team_metrics` value (``success_rate``:
    binomial)."""
    n = robots[0].alive.shape[1]
    scores = [team_metrics(robots, dt, episodes=[i], **kwargs) for i in range(n)]
    return standard_errors(scores, TEAM_METRIC_NAMES, binomial=("success_rate",))
