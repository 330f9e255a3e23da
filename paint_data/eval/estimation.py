"""Intent-estimation errors, the paper's Table II "Est." columns, overall and by slice.

    force_mae_n     mean |F_hat - F| over frames and the x and y axes      (N)
    torque_mae_nm   mean |tau_hat - tau| over frames                        (N·m)

Slices: payload-mass bins (2, 4, 8 kg, each +-1 kg) and intent phases (``hold``: constant for
at least 0.5 s, ``ramp``: changing).
"""

from __future__ import annotations

import numpy as np

__all__ = ["estimation_errors", "estimation_report", "MASS_BINS_KG", "MASS_BIN_HALF_WIDTH_KG"]

MASS_BINS_KG = (2, 4, 8)
MASS_BIN_HALF_WIDTH_KG = 1.0


def estimation_errors(pred: np.ndarray, true: np.ndarray) -> dict[str, float]:
    """Force and torque MAE of (n, 3) estimates against the true (n, 3) wrench."""
    error = np.abs(np.asarray(pred, dtype=np.float64) - np.asarray(true, dtype=np.float64))
    if len(error) == 0:
        return {"force_mae_n": float("nan"), "torque_mae_nm": float("nan"), "frames": 0}
    return {"force_mae_n": float(error[:, :2].mean()), "torque_mae_nm": float(error[:, 2].mean()),
            "frames": int(len(error))}


def estimation_report(pred: np.ndarray, true: np.ndarray, mass_kg: np.ndarray,
                      phases: dict[str, np.ndarray] | None = None) -> dict:
    """``{force_mae_n, torque_mae_nm, frames, per_mass: {"2": {...}, ...}, per_phase: {...}}``."""
    report = estimation_errors(pred, true)
    report["per_mass"] = {}
    for centre in MASS_BINS_KG:
        rows = np.abs(mass_kg - centre) <= MASS_BIN_HALF_WIDTH_KG
        report["per_mass"][str(centre)] = estimation_errors(pred[rows], true[rows])
    if phases is not None:
        report["per_phase"] = {name: estimation_errors(pred[rows], true[rows])
                               for name, rows in phases.items()}
    return report
