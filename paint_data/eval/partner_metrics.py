"""What a leader has to do to move the payload where it wants: effort, path deviation and
smoothness, from a recorded trajectory (any partner; the reference needs an emergent leader).

    leader_force_mean_n    mean ||F_leader,xy|| over the alive steps (N)
    leader_force_p95_n     its 95th percentile (N)
    leader_impulse_n_s_per_m
                           sum ||F_leader,xy|| dt over the episode divided by the distance the
                           payload travelled (N·s/m): the push it took per metre moved
    path_deviation_m       mean distance of the handle from the leader's hidden reference (m,
                           emergent leaders only; the handle after a step against the
                           reference at its start, 20 ms apart)
    sparc                  spectral arc length of the payload's speed profile (Balasubramanian
                           et al. 2015: cut-off 10 Hz, amplitude threshold 0.05; closer to 0 is
                           smoother; about -1.6 for one minimum-jerk reach), averaged over
                           episodes
    carrying_speed_p50_m_s median planar speed of the payload, each speed the distance it
                           covered in a 1 s window (every window of alive steps, sliding by
                           one step, of every episode) over 1 s (m/s): the paper's "median
                           carrying speed" (Sec. V-E); the window averages out the gait's
                           sway (1.6-2 Hz), which instantaneous speeds would count
    carrying_speed_moving_p50_m_s
                           the same over the windows it moves faster than 0.05 m/s (m/s)
"""

from __future__ import annotations

import numpy as np

from paint_data.eval.rollout import Trajectory
from paint_data.task import CONTROL_DT_S

__all__ = ["partner_metrics", "sparc", "PARTNER_METRIC_NAMES"]

PARTNER_METRIC_NAMES = ("leader_force_mean_n", "leader_force_p95_n", "leader_impulse_n_s_per_m",
                        "path_deviation_m", "sparc", "carrying_speed_p50_m_s",
                        "carrying_speed_moving_p50_m_s")
MOVING_SPEED_M_S = 0.05  # slower counts as standing for carrying_speed_moving_p50_m_s
CARRYING_WINDOW_S = 1.0


def sparc(speed: np.ndarray, dt: float = CONTROL_DT_S, cutoff_hz: float = 10.0,
          threshold: float = 0.05, padding: int = 4) -> float:
    """Spectral arc length of a (T,) speed profile (dimensionless, <= 0)."""
    speed = np.asarray(speed, dtype=np.float64)
    if speed.size < 4 or not np.any(speed > 0):
        return float("nan")
    n = int(2 ** np.ceil(np.log2(speed.size) + padding))
    spectrum = np.abs(np.fft.rfft(speed, n))
    freq = np.fft.rfftfreq(n, dt)
    spectrum = spectrum / max(spectrum.max(), 1e-12)
    band = freq <= cutoff_hz
    freq, spectrum = freq[band], spectrum[band]
    above = np.flatnonzero(spectrum >= threshold)
    last = above[-1] + 1 if above.size else 2
    freq, spectrum = freq[:last], spectrum[:last]
    d_freq = np.diff(freq) / (freq[-1] - freq[0] if freq[-1] > freq[0] else 1.0)
    return float(-np.sum(np.sqrt(d_freq ** 2 + np.diff(spectrum) ** 2)))


def partner_metrics(traj: Trajectory, dt: float = CONTROL_DT_S,
                    episodes: np.ndarray | None = None) -> dict:
    """The module's metrics over the episodes ``episodes`` (all when None)."""
    if traj.leader_wrench is None:
        raise ValueError("partner metrics need the leader's wrench (observation.leader.wrench)")
    select = np.arange(traj.alive.shape[1]) if episodes is None else np.asarray(episodes)
    alive = traj.alive[:, select]
    force = np.linalg.norm(traj.leader_wrench[:, select, :2], axis=-1)
    payload = traj.payload_xy[:, select]
    impulses, smoothness, speeds = [], [], []
    window = int(round(CARRYING_WINDOW_S / dt))  # steps per carrying-speed window
    for j in range(len(select)):
        rows = np.flatnonzero(alive[:, j])
        if rows.size < 2:
            continue
        path = payload[rows, j]
        travelled = np.linalg.norm(np.diff(path, axis=0), axis=-1).sum()
        if travelled > 0.05:
            impulses.append(force[rows, j].sum() * dt / travelled)
        speed = np.linalg.norm(np.gradient(path, dt, axis=0), axis=-1)
        smoothness.append(sparc(speed, dt))
        if rows.size > window:
            speeds.append(np.linalg.norm(path[window:] - path[:-window], axis=-1)
                          / (window * dt))
    deviation = float("nan")
    if traj.leader_reference is not None:
        gap = np.linalg.norm(traj.partner_xy[:, select] - traj.leader_reference[:, select, :2],
                             axis=-1)
        deviation = float(gap[alive].mean()) if alive.any() else float("nan")
    return {
        "leader_force_mean_n": float(force[alive].mean()) if alive.any() else float("nan"),
        "leader_force_p95_n": float(np.percentile(force[alive], 95)) if alive.any() else
        float("nan"),
        "leader_impulse_n_s_per_m": float(np.mean(impulses)) if impulses else float("nan"),
        "path_deviation_m": deviation,
        "sparc": float(np.nanmean(smoothness)) if smoothness else float("nan"),
        **_carrying_speeds(np.concatenate(speeds) if speeds else np.zeros(0)),
    }


def _carrying_speeds(speed: np.ndarray) -> dict:
    """Median payload speed (m/s) over ``speed``'s windows, and over those it moves."""
    moving = speed[speed > MOVING_SPEED_M_S]
    return {"carrying_speed_p50_m_s": float(np.median(speed)) if speed.size else float("nan"),
            "carrying_speed_moving_p50_m_s": float(np.median(moving)) if moving.size
            else float("nan")}
