"""Task constants of the paper's transport task, each with one home, and the two task-level
definitions every metric shares: the hold phase and the estimation error.

    CONTROL_DT_S            0.02 s: the HL (and LL) policy period, 50 Hz (paper Sec. IV)
    FPS                     50: the dataset frame rate, derived from CONTROL_DT_S
    FORCE_GAIN_N_PER_M_S    40 N per m/s: the intent-to-velocity gain B_force (Table I, II)
    TORQUE_GAIN_NM_PER_RAD_S 10 N·m per rad/s: the intent-to-yaw-rate gain B_torque
    EVAL_MASSES_KG          (2, 4, 8) kg: Table II's payload masses
    MASS_BIN_HALF_WIDTH_KG  1 kg: a dataset frame belongs to mass bin m when |mass - m| <= 1
    HOLD_SETTLE_S           1 s: the hold ("steady-state transport") phase is every step whose
                            intent has been constant and non-zero for at least this long
    MIN_ALIGNMENT_FORCE_N   5 N: intent alignment is averaged where ||F_xy|| reaches this

The exact follower of an intent (F_x, F_y, tau_z) moves its base at (F_x, F_y) / 40 m/s and
turns at tau_z / 10 rad/s (:func:`follower_twist`); the tracking errors, the tracking rewards,
the ``admittance`` policy and the trace figures all use that map.
"""

from __future__ import annotations

import numpy as np

__all__ = ["CONTROL_DT_S", "FPS", "FORCE_GAIN_N_PER_M_S", "TORQUE_GAIN_NM_PER_RAD_S",
           "EVAL_MASSES_KG", "MASS_BIN_HALF_WIDTH_KG", "HOLD_SETTLE_S", "MIN_ALIGNMENT_FORCE_N",
           "INTENT_GAINS", "follower_twist", "hold_mask", "estimation_error"]

CONTROL_DT_S = 0.02
FPS = int(round(1.0 / CONTROL_DT_S))
FORCE_GAIN_N_PER_M_S = 40.0
TORQUE_GAIN_NM_PER_RAD_S = 10.0
INTENT_GAINS = np.array([FORCE_GAIN_N_PER_M_S, FORCE_GAIN_N_PER_M_S, TORQUE_GAIN_NM_PER_RAD_S])
EVAL_MASSES_KG = (2.0, 4.0, 8.0)
MASS_BIN_HALF_WIDTH_KG = 1.0
HOLD_SETTLE_S = 1.0
MIN_ALIGNMENT_FORCE_N = 5.0
_CHANGE_TOLERANCE = 1e-6  # N or N·m: smaller steps count as "constant" (float32 datasets)


def follower_twist(intent: np.ndarray) -> np.ndarray:
    """(..., 3) base vx, vy (m/s) and yaw rate (rad/s) of the exact follower of (..., 3)
    intents Fx, Fy (N), tau_z (N·m)."""
    return np.asarray(intent, dtype=np.float64) / INTENT_GAINS


def hold_mask(wrench: np.ndarray, dt: float = CONTROL_DT_S, settle_s: float = HOLD_SETTLE_S,
              episode_start: np.ndarray | None = None) -> np.ndarray:
    """True where the intent has been constant and non-zero for at least ``settle_s``.

    Args:
        wrench: (T, ..., 3) intents over T consecutive steps (time first; any batch axes).
        dt: step period (s).
        settle_s: how long the intent must have been constant (s).
        episode_start: (T,) bool, True where a new episode starts along the time axis (frames
            of several episodes concatenated, as in a dataset); None: one episode per column.

    Returns:
        (T, ...) bool.
    """
    wrench = np.asarray(wrench)
    steps = np.arange(wrench.shape[0]).reshape((-1,) + (1,) * (wrench.ndim - 2))
    changed = np.zeros(wrench.shape[:-1], bool)
    changed[1:] = np.any(np.abs(np.diff(wrench, axis=0)) > _CHANGE_TOLERANCE, axis=-1)
    changed[0] = True
    if episode_start is not None:
        changed |= np.asarray(episode_start, bool).reshape(steps.shape)
    last_change = np.maximum.accumulate(np.where(changed, steps, 0), axis=0)
    nonzero = np.any(np.abs(wrench) > _CHANGE_TOLERANCE, axis=-1)
    return ((steps - last_change) * dt >= settle_s) & nonzero


def estimation_error(estimate: np.ndarray, true: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-step force and torque estimation errors, Table II's "Est." columns.

    Args:
        estimate, true: (..., 3) Fx, Fy (N), tau_z (N·m).

    Returns:
        force error (...,): mean of |F_hat - F| over the x and y axes (N);
        torque error (...,): |tau_hat - tau| (N·m).
    """
    error = np.abs(np.asarray(estimate, dtype=np.float64) - np.asarray(true, dtype=np.float64))
    return error[..., :2].mean(axis=-1), error[..., 2]
