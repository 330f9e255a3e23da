"""The paper's Table II (simulation, 2 / 4 / 8 kg), for side-by-side comparison.

Transcribed from the paper's LaTeX source (``../shared/seed``). ``None`` marks a cell the paper
leaves empty (methods without an estimator). The paper reports no fall rate or payload tilt.
"""

from __future__ import annotations

__all__ = ["PAPER_TABLE2", "PAPER_METHOD_NAMES", "paper_estimation_errors"]

PAPER_METHOD_NAMES = {
    "damped_arm": "Damped Arm", "pure_rl_4": "Pure RL-4", "bc_4": "BC Distill.-4",
    "force_est_4": "Force Est.-4", "paint_4": "PAINT-4", "paint_8": "PAINT-8",
    "paint_1": "PAINT-1",
}

_NO_ESTIMATE = (None, None, None)
PAPER_TABLE2: dict[str, dict[str, tuple]] = {
    "damped_arm": {"lin_tracking_error": (0.331, 0.290, 0.294),
                   "ang_tracking_error": (0.563, 0.491, 0.452),
                   "force_est_error": _NO_ESTIMATE, "torque_est_error": _NO_ESTIMATE,
                   "ee_force": (8.403, 14.671, 27.910), "ee_torque": (4.168, 6.241, 12.637),
                   "intent_alignment": (0.612, 0.615, 0.465)},
    "pure_rl_4": {"lin_tracking_error": (0.143, 0.179, 0.237),
                  "ang_tracking_error": (0.120, 0.163, 0.333),
                  "force_est_error": _NO_ESTIMATE, "torque_est_error": _NO_ESTIMATE,
                  "ee_force": (3.351, 10.791, 25.031), "ee_torque": (1.605, 3.617, 11.566),
                  "intent_alignment": (0.880, 0.902, 0.754)},
    "bc_4": {"lin_tracking_error": (0.224, 0.254, 0.275),
             "ang_tracking_error": (0.364, 0.373, 0.451),
             "force_est_error": _NO_ESTIMATE, "torque_est_error": _NO_ESTIMATE,
             "ee_force": (10.712, 17.138, 29.722), "ee_torque": (2.364, 6.898, 12.835),
             "intent_alignment": (0.785, 0.736, 0.557)},
    "force_est_4": {"lin_tracking_error": (0.138, 0.148, 0.225),
                    "ang_tracking_error": (0.132, 0.157, 0.309),
                    "force_est_error": (3.321, 4.361, 7.875),
                    "torque_est_error": (0.640, 0.921, 2.779),
                    "ee_force": (2.269, 7.404, 27.319), "ee_torque": (1.596, 3.401, 10.935),
                    "intent_alignment": (0.908, 0.910, 0.777)},
    "paint_4": {"lin_tracking_error": (0.120, 0.142, 0.220),
                "ang_tracking_error": (0.111, 0.119, 0.284),
                "force_est_error": (3.041, 4.008, 7.956),
                "torque_est_error": (0.781, 0.923, 2.881),
                "ee_force": (2.929, 7.291, 25.982), "ee_torque": (1.857, 2.346, 10.621),
                "intent_alignment": (0.923, 0.915, 0.781)},
    "paint_8": {"lin_tracking_error": (0.119, 0.135, 0.202),
                "ang_tracking_error": (0.105, 0.150, 0.252),
                "force_est_error": (2.764, 3.471, 6.658),
                "torque_est_error": (0.566, 1.022, 2.591),
                "ee_force": (2.024, 7.136, 25.962), "ee_torque": (1.098, 2.688, 10.055),
                "intent_alignment": (0.927, 0.921, 0.842)},
    "paint_1": {"lin_tracking_error": (0.140, 0.168, 0.267),
                "ang_tracking_error": (0.123, 0.140, 0.315),
                "force_est_error": (4.367, 5.117, 8.041),
                "torque_est_error": (0.972, 1.159, 3.387),
                "ee_force": (3.663, 11.213, 28.746), "ee_torque": (1.672, 3.720, 11.278),
                "intent_alignment": (0.905, 0.901, 0.669)},
}


def paper_estimation_errors(method: str) -> dict[str, tuple[float, float]]:
    """{"2": (force MAE N, torque MAE N·m), "4": ..., "8": ...} of a method of Table II."""
    row = PAPER_TABLE2[method]
    return {mass: (force, torque) for mass, force, torque in
            zip(("2", "4", "8"), row["force_est_error"], row["torque_est_error"])}
