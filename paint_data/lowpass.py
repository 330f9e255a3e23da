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
"""

from __future__ import annotations

import numpy as np

__all__ = ["lowpass_gain", "episode_lowpass", "cascade_step"]


def lowpass_gain(time_constant_s: float, dt_s: float) -> float:
    """g of the recurrence for a time constant ``time_constant_s`` (s, >= 0) at step ``dt_s``."""
    return dt_s / (time_constant_s + dt_s)


def cascade_step(stages: np.ndarray, x: np.ndarray, gain: float,
                 start: bool | np.ndarray = False) -> np.ndarray:
    """Advance (rows, S, ...) ``stages`` of S filters in series one step, in place: stage 0
    towards (rows, ...) ``x``, stage s towards stage s - 1's new value. Rows where ``start``
    (a bool, or one per row) is True restart: every stage is set to x. Returns the last stage
    (a view)."""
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
