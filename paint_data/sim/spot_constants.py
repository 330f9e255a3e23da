"""Spot-with-arm constants: joint names, default poses and the locomotion policy's index maps.

Facts from the judo-rai 0.1.0 ``spot_primitive`` model and its ``spot_locomotion.onnx`` policy
(``../shared/DESIGN.md`` §1). "MuJoCo order" is the model's joint order; "policy order" is the
joint order the locomotion network was trained with (hx x4, hy x4, kn x4, arm, gripper).
"""

import numpy as np

LEG_JOINTS = (
    "fl_hx", "fl_hy", "fl_kn",
    "fr_hx", "fr_hy", "fr_kn",
    "hl_hx", "hl_hy", "hl_kn",
    "hr_hx", "hr_hy", "hr_kn",
)
ARM_JOINTS = ("arm_sh0", "arm_sh1", "arm_el0", "arm_el1", "arm_wr0", "arm_wr1")
GRIPPER_JOINT = "arm_f1x"
ACTUATED_JOINTS = LEG_JOINTS + ARM_JOINTS + (GRIPPER_JOINT,)  # 19, MuJoCo order
BASE_BODY = "body"
GRIPPER_BODY = "arm_link_wr1"  # the gripper housing with the fixed jaw; the grasp is welded here
FOOT_SITES = ("site_front_left", "site_front_right", "site_rear_left", "site_rear_right")

CONTROL_DT = 0.02  # s, 50 Hz policy rate
PHYSICS_DT = 0.01  # s
N_SUBSTEPS = 2

# Locomotion observation: joint i of the policy order is MuJoCo joint MUJOCO_TO_POLICY_19[i].
MUJOCO_TO_POLICY_19 = np.array([12, 0, 3, 6, 9, 13, 1, 4, 7, 10, 14, 2, 5, 8, 11, 15, 16, 17, 18])
POLICY_JOINT_OFFSETS_19 = np.array(
    [0, .12, -.12, .12, -.12, -.9, .5, .5, .5, .5, 1.8, -1, -1, -1, -1, 0, -.9, 0, -1.54],
    dtype=np.float32,
)
# Locomotion output: leg target k (MuJoCo order) is policy output POLICY_TO_MUJOCO_12[k].
POLICY_TO_MUJOCO_12 = np.array([0, 4, 8, 1, 5, 9, 2, 6, 10, 3, 7, 11])
POLICY_LEG_OFFSETS_12 = np.array(
    [.12, -.12, .12, -.12, .5, .5, .5, .5, -1, -1, -1, -1], dtype=np.float32
)
LOCOMOTION_ACTION_SCALE = 0.2
LOCOMOTION_OBS_DIM = 84
LOCOMOTION_ACT_DIM = 12

STANDING_HEIGHT = 0.52  # m, torso height the policy is commanded to hold
STANDING_LEGS = np.array(
    [.12, .72, -1.45, -.12, .72, -1.45, .12, .72, -1.45, -.12, .72, -1.45]
)  # rad, MuJoCo order
ARM_DEFAULT = np.array([0.0, -0.9, 1.8, 0.0, -0.9, 0.0])  # rad, "unstowed"
# rad, folded on the back: judo-rai's ARM_STOWED_POS, the arm pose its LL runs with use_arm=False
ARM_STOWED = np.array([0.0, -3.11, 3.13, 1.56, 0.0, -1.56])
GRIPPER_CLOSED = 0.0
