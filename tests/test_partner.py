"""The partner's wrench (paint_data/sim/partner.py) on hand-computed cases.

Conventions checked: the intent (Fx, Fy, tau_z) is in the heading frame (rotated into the
world by the base yaw); the returned row is MuJoCo's ``xfrc_applied`` (force, then torque
about the payload's centre of mass, world frame). The moment of that wrench about another
point p is M_p = M_com + (com - p) x F.
"""

import numpy as np
import pytest

from paint_data.errors import ConfigError
from paint_data.sim.partner import PartnerConfig, heading_to_world, partner_xfrc

INTENT = np.array([10.0, 20.0, 3.0])  # Fx, Fy (N), tau_z (N·m), heading frame
MASS = 4.0  # kg: the default half share of its weight is 0.5 * 4 * 9.81 = 19.62 N


def _moment_about(xfrc, com, point):
    return xfrc[3:] + np.cross(com - point, xfrc[:3])


def _xfrc(config, yaw, com, handle, grasp, intent=INTENT, mass=MASS, vel_z=0.0,
          target_z=None):
    """One row; the handle at its target height unless told."""
    target_z = handle[2] if target_z is None else target_z
    return partner_xfrc(config, intent[None], np.array([yaw]), handle[None], np.array([vel_z]),
                        np.array([target_z]), com[None], np.array([mass]), grasp[None])[0]


# A 1.6 m payload along the heading: COM in the middle, the robot's grasp 0.8 m behind it,
# the partner's handle 0.8 m ahead. yaw 0: heading along world +x; yaw pi/2: along world +y.
CASES = {
    0.0: dict(com=np.array([0.0, 0.0, 1.0]), handle=np.array([0.8, 0.0, 1.0]),
              grasp=np.array([-0.8, 0.0, 1.0])),
    np.pi / 2: dict(com=np.array([1.0, 2.0, 0.9]), handle=np.array([1.0, 2.8, 0.9]),
                    grasp=np.array([1.0, 1.2, 0.9])),
}
WORLD_FORCE = {0.0: [10.0, 20.0], np.pi / 2: [-20.0, 10.0]}  # (10, 20) rotated by the yaw


@pytest.mark.parametrize("yaw", list(CASES))
@pytest.mark.parametrize("reference", ["grasp", "handle"])
def test_planar_force_is_the_intent_in_world_and_tau_z_is_the_moment_at_the_reference(
        yaw, reference):
    case = CASES[yaw]
    xfrc = _xfrc(PartnerConfig(intent_reference=reference), yaw, **case)
    np.testing.assert_allclose(xfrc[:2], WORLD_FORCE[yaw], atol=1e-12)
    np.testing.assert_allclose(xfrc[2], 0.5 * MASS * 9.81, atol=1e-12)  # handle at target
    point, other = ((case["grasp"], case["handle"]) if reference == "grasp"
                    else (case["handle"], case["grasp"]))
    assert _moment_about(xfrc, case["com"], point)[2] == pytest.approx(3.0, abs=1e-12)
    # about the other end the lever arm of the 1.6 m payload adds +-(1.6 m x 20 N) = 32 N·m
    lever = 1.6 * 20.0 * (1 if reference == "grasp" else -1)
    assert _moment_about(xfrc, case["com"], other)[2] == pytest.approx(3.0 - lever, abs=1e-12)


def test_whole_rows_by_hand():
    # grasp reference, yaw 0: torque_com = (grasp - com) x F + (handle - com) x F_vert + tau_z
    #   (-0.8, 0, 0) x (10, 20, 0) = (0, 0, -16);  (0.8, 0, 0) x (0, 0, 19.62) = (0, -15.696, 0)
    xfrc = _xfrc(PartnerConfig(), 0.0, **CASES[0.0])
    np.testing.assert_allclose(xfrc, [10.0, 20.0, 19.62, 0.0, -15.696, -13.0], atol=1e-12)
    # handle reference, yaw 0: (0.8, 0, 0) x (10, 20, 0) = (0, 0, 16) -> tau_z at com = 19
    xfrc = _xfrc(PartnerConfig(intent_reference="handle"), 0.0, **CASES[0.0])
    np.testing.assert_allclose(xfrc, [10.0, 20.0, 19.62, 0.0, -15.696, 19.0], atol=1e-12)
    # grasp reference, yaw pi/2: F = (-20, 10, 0); (0, -0.8, 0) x F = (0, 0, -16);
    #   (0, 0.8, 0) x (0, 0, 19.62) = (15.696, 0, 0)
    xfrc = _xfrc(PartnerConfig(), np.pi / 2, **CASES[np.pi / 2])
    np.testing.assert_allclose(xfrc, [-20.0, 10.0, 19.62, 15.696, 0.0, -13.0], atol=1e-12)


def test_vertical_support_is_share_of_weight_plus_spring_damper_clipped():
    com = np.array([0.0, 0.0, 1.0])
    grasp = np.array([-0.8, 0.0, 1.0])
    no_intent = np.zeros(3)
    default = PartnerConfig()  # k = 150 N/m, c = 20 N·s/m, share 0.5, max 120 N
    cases = [  # (config, mass, handle z, target z, handle vz, expected F_z)
        # 0.5*4*9.81 + 150*(1.0 - 0.9) - 20*0.5 = 19.62 + 15 - 10
        (default, 4.0, 0.9, 1.0, 0.5, 24.62),
        # 0.5*1*9.81 + 150*(1.0 - 1.2) = 4.905 - 30 < 0: a hand only lifts
        (default, 1.0, 1.2, 1.0, 0.0, 0.0),
        # 0.5*20*9.81 + 150*0.5 + 20*1.0 = 193.1 > 120: the partner's limit
        (default, 20.0, 0.5, 1.0, -1.0, 120.0),
        # 0.25*8*9.81 + 100*0.05 + 10*0.2 = 19.62 + 5 + 2
        (PartnerConfig(stiffness_n_per_m=100.0, damping_n_s_per_m=10.0, weight_share=0.25,
                       max_vertical_force_n=50.0), 8.0, 0.95, 1.0, -0.2, 26.62),
        # the same config past its 50 N limit: 19.62 + 100*0.4 = 59.62
        (PartnerConfig(stiffness_n_per_m=100.0, damping_n_s_per_m=10.0, weight_share=0.25,
                       max_vertical_force_n=50.0), 8.0, 0.6, 1.0, 0.0, 50.0),
    ]
    for config, mass, z, target, vz, expected in cases:
        handle = np.array([0.8, 0.0, z])
        xfrc = _xfrc(config, 0.0, com, handle, grasp, intent=no_intent, mass=mass,
                     vel_z=vz, target_z=target)
        np.testing.assert_allclose(xfrc[:3], [0.0, 0.0, expected], atol=1e-9)
        # with no intent the only torque is the vertical force's lever arm about the COM
        np.testing.assert_allclose(xfrc[3:], np.cross(handle - com, [0.0, 0.0, expected]),
                                   atol=1e-9)


def test_rows_are_independent_in_a_batch():
    """Two rows in one call give what each gives alone (no mixing across the batch)."""
    config = PartnerConfig()
    yaws = list(CASES)
    rows = [_xfrc(config, yaw, **CASES[yaw]) for yaw in yaws]
    batch = partner_xfrc(config, np.stack([INTENT, INTENT]), np.array(yaws),
                         np.stack([CASES[y]["handle"] for y in yaws]), np.zeros(2),
                         np.array([CASES[y]["handle"][2] for y in yaws]),
                         np.stack([CASES[y]["com"] for y in yaws]), np.full(2, MASS),
                         np.stack([CASES[y]["grasp"] for y in yaws]))
    np.testing.assert_allclose(batch, np.stack(rows), atol=1e-12)


def test_heading_to_world_rotates_by_the_yaw():
    vec = np.array([[1.0, 0.0], [1.0, 2.0], [3.0, 4.0], [1.0, 1.0]])
    yaw = np.array([np.pi / 2, np.pi, 0.0, -np.pi / 4])
    expected = [[0.0, 1.0], [-1.0, -2.0], [3.0, 4.0], [np.sqrt(2.0), 0.0]]
    np.testing.assert_allclose(heading_to_world(vec, yaw), expected, atol=1e-12)


@pytest.mark.parametrize("kwargs, message", [
    ({"stiffness_n_per_m": -1.0}, "stiffness and damping must be >= 0"),
    ({"damping_n_s_per_m": -0.1}, "stiffness and damping must be >= 0"),
    ({"weight_share": 1.5}, r"weight_share must be in \[0, 1\], got 1.5"),
    ({"intent_reference": "hand"}, "unknown intent_reference 'hand'; choose grasp or handle"),
])
def test_config_rejects_bad_values(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        PartnerConfig(**kwargs)
