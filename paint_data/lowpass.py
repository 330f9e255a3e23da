"""The first-order low-pass of the policy's wrench (``EnvConfig.wrench_lowpass_s``) and of a
filtered student's estimate (``StudentConfig.estimate_lowpass_s``): one recurrence, so the
student's filter over its estimate is the one its teacher's labels were made through.

    y_0 = x_0,    y_t = y_{t-1} + g (x_t - y_{t-1}),    g = dt / (tau + dt)

With tau = 0 the gain is 1: no filter. A wrench through it lags by about tau (s); a loop of
rate k (s^-1) through it is damped as long as k * tau stays moderate (docs/teams.md, "A seventh
probe": the teammate loop through a rigid grasp).

``EnvConfig.wrench_lowpass_order`` = S puts S such stages in series (:func:`cascade_step`),
each of time constant tau: a critically damped filter of order S whose slow-signal lag is
S * tau and whose attenuation of a fast oscillation of frequency f is about (2 pi f tau)^-S.
For the same attenuation of a fast oscillation, two stages lag less than one (docs/teams.md,
"A ninth probe").

:class:`WrenchFilter` runs that cascade over robot rows, each with its own time constant, and
optionally the *oscillation latch* (``EnvConfig.oscillation_lowpass_s``): a row whose input
oscillates — the RMS over the last ``OSCILLATION_WINDOW_S`` of its planar force's part faster
than ``OSCILLATION_FAST_S`` exceeds a threshold (N) — switches to a longer time constant for
the rest of its episode. A robot locked to teammates through a rigid payload oscillates
against them within a fraction of a second when it answers its wrench quickly; one led by a
partner does not (docs/teams.md, "A tenth probe").
"""

from __future__ import annotations

import numpy as np

__all__ = ["lowpass_gain", "episode_lowpass", "cascade_step", "WrenchFilter",
           "OSCILLATION_FAST_S", "OSCILLATION_WINDOW_S"]

OSCILLATION_FAST_S = 0.1  # s: what is faster than this low-pass of the force is oscillation
OSCILLATION_WINDOW_S = 1.0  # s: the time constant of the oscillation's mean square


def lowpass_gain(time_constant_s, dt_s: float) -> float | np.ndarray:
    """g of the recurrence for a time constant ``time_constant_s`` (s, >= 0; a float or an
    array of them) at step ``dt_s``."""
    gain = dt_s / (np.asarray(time_constant_s, dtype=float) + dt_s)
    return float(gain) if np.ndim(gain) == 0 else gain


def cascade_step(stages: np.ndarray, x: np.ndarray, gain,
                 start: bool | np.ndarray = False) -> np.ndarray:
    """Advance (rows, S, ...) ``stages`` of S filters in series one step, in place: stage 0
    towards (rows, ...) ``x``, stage s towards stage s - 1's new value, with ``gain`` one
    float or one per row. Rows where ``start`` (a bool, or one per row) is True restart: every
    stage is set to x. Returns the last stage (a view)."""
    if np.ndim(gain):
        gain = np.asarray(gain).reshape((len(x),) + (1,) * (x.ndim - 1))
    target = x
    for s in range(stages.shape[1]):
        stages[:, s] += gain * (target - stages[:, s])
        target = stages[:, s]
    restart = np.broadcast_to(np.asarray(start, dtype=bool), (len(x),))
    if restart.any():
        stages[restart] = x[restart][:, None]
    return stages[:, -1]


def episode_lowpass(x: np.ndarray, episode_index: np.ndarray, gain: float) -> np.ndarray:
    """The recurrence over (N, ...) frames ``x`` of consecutive episodes (``episode_index``
    (N,), each episode's frames in order), restarted at each episode's first frame.

    Vectorised over episodes: one numpy step per frame position, not per frame.
    """
    x = np.asarray(x)
    episode_index = np.asarray(episode_index)
    start = np.r_[True, episode_index[1:] != episode_index[:-1]]
    first = np.flatnonzero(start)
    position = np.arange(len(x)) - np.repeat(first, np.diff(np.r_[first, len(x)]))
    y = np.array(x, dtype=np.float64, copy=True)
    order = np.argsort(position, kind="stable")  # frames grouped by their position
    bounds = np.searchsorted(position[order], np.arange(int(position.max(initial=0)) + 2))
    for p in range(1, len(bounds) - 1):
        rows = order[bounds[p]:bounds[p + 1]]
        y[rows] = y[rows - 1] + gain * (x[rows] - y[rows - 1])
    return y.astype(x.dtype, copy=False)


class WrenchFilter:
    """The low-pass of (rows, 3) wrenches Fx, Fy (N), tau_z (N·m), one filter per robot row.

    With a latch a second cascade of time constant ``latched_s`` runs beside the first from
    each episode's start, and a latched row shows it from then on: after the latch the row's
    output is the one a fixed ``latched_s`` filter would show, not a slowed copy of what the
    fast one had let through (a team's grasp transient in its first tenth of a second).

    Args:
        rows: robot rows.
        dt_s: the step (s).
        time_constant_s: every row's time constant (s, >= 0; 0: the row's wrench passes as it
            is); :attr:`time_constant_s` holds one per row, which a caller may set per episode.
        order: first-order stages in series (:func:`cascade_step`).
        latched_s: the time constant (s) a row switches to once it oscillates; 0: no latch.
        threshold_n: the RMS (N) of the planar force's fast part that latches a row.

    Attributes:
        shown: (rows, 3) the filter's output.
        latched: (rows,) bool the row has switched to ``latched_s`` in this episode.
        oscillation_n: (rows,) the RMS (N) of the planar force's fast part over the last
            ``OSCILLATION_WINDOW_S`` (0 without a latch).
    """

    def __init__(self, rows: int, dt_s: float, time_constant_s: float = 0.0, order: int = 1,
                 latched_s: float = 0.0, threshold_n: float = np.inf):
        self.dt_s, self.latched_s, self.threshold_n = dt_s, latched_s, threshold_n
        self.time_constant_s = np.full(rows, float(time_constant_s))
        self.stages = np.zeros((rows, order, 3))
        self.latched_stages = np.zeros((rows, order, 3)) if latched_s else None
        self.shown = np.zeros((rows, 3))
        self.latched = np.zeros(rows, dtype=bool)
        self.oscillation_n = np.zeros(rows)
        self._fast = np.zeros((rows, 2))
        self._mean_square = np.zeros(rows)

    def step(self, x: np.ndarray, rows=None, start: bool | np.ndarray = False,
             start_latched: bool | np.ndarray = False,
             latched_x: np.ndarray | None = None) -> np.ndarray:
        """Advance the filters of ``rows`` (None: all; else an index array or slice) one step
        towards their (k, 3) wrenches ``x``; rows where ``start`` (a bool or one per row)
        restart their episode: their stages start at x and their latch is released, or
        tripped where ``start_latched`` (a bool or one per row) is True. ``latched_x``, when
        given, is a second (k, 3) reading of the same wrench that the detector and the latched
        cascade read instead of ``x`` (a second estimator for the latched side). Returns the
        rows' (k, 3) output (a copy)."""
        rows = slice(None) if rows is None else rows
        latched_x = x if latched_x is None else latched_x
        restart = np.broadcast_to(np.asarray(start, dtype=bool), (len(x),))
        start_latched = np.broadcast_to(np.asarray(start_latched, dtype=bool), (len(x),))
        shown = _advance(self.stages, rows, x, lowpass_gain(self.time_constant_s[rows],
                                                              self.dt_s), restart)
        if self.latched_stages is not None:
            slow = _advance(self.latched_stages, rows, latched_x,
                            lowpass_gain(self.latched_s, self.dt_s), restart)
            latched = self._detect(latched_x, rows, restart, start_latched)
            shown = np.where(latched[:, None], slow, shown)
        self.shown[rows] = shown
        return shown

    def _detect(self, x: np.ndarray, rows, restart: np.ndarray,
                start_latched: np.ndarray) -> np.ndarray:
        """Advance the oscillation detector of ``rows``; returns their latch."""
        fast, mean_square = self._fast[rows], self._mean_square[rows]
        planar = x[:, :2]
        fast += lowpass_gain(OSCILLATION_FAST_S, self.dt_s) * (planar - fast)
        residual = np.sum((planar - fast) ** 2, axis=1)
        mean_square += lowpass_gain(OSCILLATION_WINDOW_S, self.dt_s) * (residual - mean_square)
        fast[restart], mean_square[restart] = planar[restart], 0.0
        oscillation = np.sqrt(mean_square)
        latched = np.where(restart, start_latched, self.latched[rows]) | \
            (oscillation > self.threshold_n)
        self._fast[rows], self._mean_square[rows] = fast, mean_square
        self.latched[rows], self.oscillation_n[rows] = latched, oscillation
        return latched


def _advance(stages: np.ndarray, rows, x: np.ndarray, gain, restart: np.ndarray) -> np.ndarray:
    """:func:`cascade_step` on ``stages[rows]``, written back; a copy of the last stage."""
    part = stages[rows]  # a copy for index rows
    cascade_step(part, x, gain, start=restart)
    stages[rows] = part
    return part[:, -1].copy()
