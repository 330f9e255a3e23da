"""The partner at the far end of the payload: it carries its share and pushes with intent.

The partner holds its handle at a target height with a vertical spring-damper plus a
feed-forward of its share of the payload weight (as a person's arm does), and applies the
planar intent wrench (Fx, Fy in N, tau_z in N·m, heading frame) at the same handle.

What (Fx, Fy, tau_z) means: by default (``intent_reference="grasp"``) it is the partner's
planar wrench *expressed at the robot's grasp point*, i.e. the force and the yaw moment about
the gripper that the robot is asked to follow. Physically the partner's hand at the far end
applies the same force plus the couple tau_z - ((p_handle - p_grasp) x F)_z; the resultant on
the payload is identical. Without this reading, a lateral push at the far end of a 1.6 m box
adds up to 60 N·m of yaw moment about the robot, which swamps the paper's +-10 N·m torque
intents and makes lateral intent indistinguishable from turning (and spins the LL over).
``intent_reference="handle"`` takes tau_z as the moment at the handle instead.

MuJoCo applies ``xfrc_applied`` at a body's centre of mass, so everything is moved there:
torque_com = tau_z e_z + (p_ref - p_com) x F_planar + (p_handle - p_com) x F_vertical.

The force is recomputed once per 50 Hz control step and held over the physics substeps. The
gains keep that explicit update stable down to the lightest simulated payload (0.3 kg):
k dt^2 / m_eff and c dt / m_eff stay well inside the explicit-integration bounds for the
arm-plus-payload effective mass at the handle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from paint_data.errors import ConfigError
from paint_data.sim.math3d import cross

__all__ = ["PartnerConfig", "partner_xfrc", "heading_to_world"]

GRAVITY = 9.81  # m/s^2


@dataclass
class PartnerConfig:
    """The partner's vertical support.

    Attributes:
        stiffness_n_per_m: vertical spring holding the handle at its target height (N/m).
        damping_n_s_per_m: vertical damper (N·s/m).
        weight_share: share of the payload weight the partner carries as feed-forward.
        max_vertical_force_n: clamp on the partner's vertical force (N), like a person's limit.
        intent_reference: ``grasp`` (the intent wrench is expressed at the robot's grasp
            point) or ``handle`` (at the partner's handle); see the module docstring.
    """

    stiffness_n_per_m: float = 150.0
    damping_n_s_per_m: float = 20.0
    weight_share: float = 0.5
    max_vertical_force_n: float = 120.0
    intent_reference: str = "grasp"

    def __post_init__(self) -> None:
        if self.stiffness_n_per_m < 0 or self.damping_n_s_per_m < 0:
            raise ConfigError("partner stiffness and damping must be >= 0")
        if not 0.0 <= self.weight_share <= 1.0:
            raise ConfigError(f"partner weight_share must be in [0, 1], got {self.weight_share}")
        if self.intent_reference not in ("grasp", "handle"):
            raise ConfigError(
                f"unknown intent_reference {self.intent_reference!r}; choose grasp or handle")


def heading_to_world(vec_xy: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Rotate (n, 2) heading-frame vectors into the world frame by the base yaw (n,) rad."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * vec_xy[:, 0] - s * vec_xy[:, 1], s * vec_xy[:, 0] + c * vec_xy[:, 1]], 1)


def partner_xfrc(config: PartnerConfig, wrench_heading: np.ndarray, base_yaw: np.ndarray,
                 handle_pos: np.ndarray, handle_vel_z: np.ndarray, target_z: np.ndarray,
                 payload_com: np.ndarray, payload_mass: np.ndarray,
                 grasp_pos: np.ndarray) -> np.ndarray:
    """The (n, 6) ``xfrc_applied`` row of the payload: force (3) then torque (3), world frame.

    Args:
        wrench_heading: (n, 3) intent Fx, Fy (N), tau_z (N·m) in the heading frame.
        base_yaw: (n,) robot base yaw (rad), defines the heading frame.
        handle_pos: (n, 3) partner handle position, world (m).
        handle_vel_z: (n,) its vertical velocity (m/s).
        target_z: (n,) height the partner holds the handle at, world (m).
        payload_com: (n, 3) payload centre of mass, world (m).
        payload_mass: (n,) payload mass (kg).
        grasp_pos: (n, 3) the robot's grasp point, world (m).
    """
    n = wrench_heading.shape[0]
    planar = np.zeros((n, 3))
    planar[:, :2] = heading_to_world(wrench_heading[:, :2], base_yaw)
    vertical = np.zeros((n, 3))
    lift = (config.weight_share * payload_mass * GRAVITY
            + config.stiffness_n_per_m * (target_z - handle_pos[:, 2])
            - config.damping_n_s_per_m * handle_vel_z)
    vertical[:, 2] = np.clip(lift, 0.0, config.max_vertical_force_n)  # a hand only lifts
    reference = grasp_pos if config.intent_reference == "grasp" else handle_pos
    torque = cross(reference - payload_com, planar) + cross(handle_pos - payload_com, vertical)
    torque[:, 2] += wrench_heading[:, 2]
    return np.concatenate([planar + vertical, torque], axis=1)
