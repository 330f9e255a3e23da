"""Intent-estimation errors, the paper's Table II "Est." columns, overall and by slice.

    force_mae_n     mean |F_hat - F| over frames and the x and y axes      (N)
    torque_mae_nm   mean |tau_hat - tau| over frames                        (N·m)

Slices: payload-mass bins (Table II's 2, 4, 8 kg, each +-1 kg) and intent phases (``hold``:
:func:`paint_data.task.hold_mask`, constant and non-zero for at least 1 s; ``ramp``: changing).
"""

from __future__ import annotations

import numpy as np

from paint_data.task import EVAL_MASSES_KG, MASS_BIN_HALF_WIDTH_KG, estimation_error

__all__ = ["estimation_errors", "estimation_report", "MASS_BINS_KG", "MASS_BIN_HALF_WIDTH_KG"]

MASS_BINS_KG = tuple(int(m) for m in EVAL_MASSES_KG)


def estimation_errors(pred: np.ndarray, true: np.ndarray) -> dict[str, float]:
    """Force and torque MAE of (n, 3) estimates against the true (n, 3) wrench."""
    if len(pred) == 0:
        return {"force_mae_n": float("nan"), "torque_mae_nm": float("nan"), "frames": 0}
    force, torque = estimation_error(pred, true)
    return {"force_mae_n": float(force.mean()), "torque_mae_nm": float(torque.mean()),
            "frames": int(len(force))}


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
