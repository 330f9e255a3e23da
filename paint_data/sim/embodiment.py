"""The observation / action contract of an embodiment: what one o_trans frame holds, what the
HL action holds, and how the HL's action reaches the LL.

One :class:`Embodiment` describes it all; the environment builds its observations and decodes
its actions from it, datasets name their columns from it, and policy and estimator files
embed its name and frame layout (:meth:`Embodiment.contract`), so a file is refused, with the
reason, in an environment of another embodiment (:meth:`Embodiment.mismatches`). Files written
before the contract existed carry none and load as the ``arm`` embodiment.

``arm`` (the paper's robot): Spot holding the payload in its 6-DoF arm.

    o_trans frame (18)  [arm q (6, rad), arm qd (6, rad/s), previous arm command (6, rad)]
    action (9)          [base vx, vy (m/s), wz (rad/s)] / envelope maxima, then
                        [arm targets - default pose] / arm_scale_rad; all in [-1, 1]
    LL command          base velocity <- action[0:3] (heading frame, clipped to the
                        envelope); arm joint targets <- action[3:9]; gripper closed

``legs`` (the paper's arm-less cross-embodiment robot, Sec. V-E): the payload rides on a mount
on top of the base; the arm stays folded at its stow pose for the whole episode (no arm-less
Spot locomotion policy exists, and the judo-rai LL expects the arm in its observation, so the
LL holds it stowed). The wrench reaches the HL only through the legs.

    o_trans frame (36)  [leg q (12, rad), leg qd (12, rad/s), the LL's previous leg joint
                        targets (12, rad)], MuJoCo leg order (fl, fr, hl, hr x hx, hy, kn)
    action (3)          [base vx, vy (m/s), wz (rad/s)] / envelope maxima, in [-1, 1]
    LL command          base velocity <- action; arm targets <- the stow pose; gripper closed

The previous leg targets play the role the previous arm command plays for ``arm``: what the
controller asked of the joints, beside what they did (their difference is the load).

The o_trans observation is H frames, oldest first, flattened: ``(n, H * frame_dim)``. A model
reading h <= H frames takes the last h (:meth:`Embodiment.last_frames`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from paint_data.errors import ConfigError
from paint_data.sim import spot_constants as spot
from paint_data.validation import MAX_HISTORY

__all__ = ["Embodiment", "ARM", "LEGS", "EMBODIMENTS", "get_embodiment",
           "embodiment_of_robot_type", "check_history_length",
           "check_history_fits"]

_ARM_JOINTS = tuple(name.removeprefix("arm_") for name in spot.ARM_JOINTS)
_BASE_ACTION = ("base.vx", "base.vy", "base.wz")


@dataclass(frozen=True)
class Embodiment:
    """One robot embodiment's observation / action contract.

    Attributes:
        name: identifier stored in datasets, policy and estimator files.
        frame_names: the channels of one o_trans frame, in order (units in ``frame_units``).
        frame_units: unit of each channel.
        action_names: the HL action's components, in order (normalised to [-1, 1]).
        base_command_slice: where the LL's base velocity command sits in the action.
        arm_target_slice: where the arm joint targets sit in the action (None: arm stowed).
        robot_type: the dataset's ``robot_type``.
        carries_on_base: the payload is mounted on the base (``legs``) instead of held in the
            gripper (``arm``).
        proprio_joints: the joints whose positions and velocities the o_trans frame holds
            (MuJoCo names), in frame order.
    """

    name: str
    frame_names: tuple[str, ...]
    frame_units: tuple[str, ...]
    action_names: tuple[str, ...]
    base_command_slice: slice
    arm_target_slice: slice | None
    robot_type: str
    carries_on_base: bool = False
    proprio_joints: tuple[str, ...] = spot.ARM_JOINTS

    @property
    def arm_pose(self) -> np.ndarray:
        """(6,) the arm's starting (and, without arm targets, constant) joint targets (rad)."""
        return spot.ARM_STOWED if self.arm_target_slice is None else spot.ARM_DEFAULT

    @property
    def frame_dim(self) -> int:
        """Values in one o_trans frame."""
        return len(self.frame_names)

    @property
    def action_dim(self) -> int:
        return len(self.action_names)

    def o_trans_width(self, history: int) -> int:
        """Width of a flattened H-frame o_trans observation."""
        return history * self.frame_dim

    def last_frames(self, o_trans: np.ndarray, history: int) -> np.ndarray:
        """The last ``history`` frames of (n, >= H * frame_dim) flattened o_trans."""
        return o_trans[:, o_trans.shape[1] - self.o_trans_width(history):]

    def newest_frame(self, o_trans: np.ndarray) -> np.ndarray:
        """(n, frame_dim) newest frame of flattened o_trans."""
        return self.last_frames(o_trans, 1)

    def frame_channel(self, frame: np.ndarray, prefix: str) -> np.ndarray:
        """Columns of (..., frame_dim) frames whose names end with ``prefix`` (e.g. ``.pos``)."""
        index = [i for i, name in enumerate(self.frame_names) if name.endswith(prefix)]
        return frame[..., index]

    def contract(self) -> dict:
        """What a policy or estimator file stores to name the contract it was made for."""
        return {"embodiment": self.name, "frame_names": list(self.frame_names),
                "action_names": list(self.action_names)}

    def mismatches(self, contract: dict | None) -> list[str]:
        """Why a file made for ``contract`` cannot run in this embodiment (empty: it can).
        ``None`` (a file written before contracts) is read as the ``arm`` contract."""
        contract = contract or ARM.contract()
        problems = []
        if contract.get("embodiment") != self.name:
            problems.append(f"it was made for the {contract.get('embodiment')!r} embodiment, "
                            f"the environment is {self.name!r}")
        elif list(contract.get("frame_names", [])) != list(self.frame_names):
            problems.append(f"its o_trans frame is {contract.get('frame_names')}, the "
                            f"environment's is {list(self.frame_names)}")
        elif "action_names" in contract and \
                list(contract["action_names"]) != list(self.action_names):
            problems.append(f"its action is {contract['action_names']}, the environment's is "
                            f"{list(self.action_names)}")
        return problems


ARM = Embodiment(
    name="arm",
    frame_names=tuple([f"{j}.pos" for j in _ARM_JOINTS] + [f"{j}.vel" for j in _ARM_JOINTS]
                      + [f"{j}.prev_cmd" for j in _ARM_JOINTS]),
    frame_units=("rad",) * 6 + ("rad/s",) * 6 + ("rad",) * 6,
    action_names=_BASE_ACTION + tuple(f"{j}.target" for j in _ARM_JOINTS),
    base_command_slice=slice(0, 3),
    arm_target_slice=slice(3, 9),
    robot_type="spot_arm",
)
LEGS = Embodiment(
    name="legs",
    frame_names=tuple([f"{j}.pos" for j in spot.LEG_JOINTS] + [f"{j}.vel" for j in spot.LEG_JOINTS]
                      + [f"{j}.prev_cmd" for j in spot.LEG_JOINTS]),
    frame_units=("rad",) * 12 + ("rad/s",) * 12 + ("rad",) * 12,
    action_names=_BASE_ACTION,
    base_command_slice=slice(0, 3),
    arm_target_slice=None,
    robot_type="spot_legs",
    carries_on_base=True,
    proprio_joints=spot.LEG_JOINTS,
)
EMBODIMENTS = {ARM.name: ARM, LEGS.name: LEGS}


def embodiment_of_robot_type(robot_type: str | None) -> Embodiment:
    """The embodiment a dataset's ``robot_type`` names (``spot_arm``, ``spot_legs``; None or
    an unknown type, as in datasets of other tools, reads as ``arm``)."""
    for body in EMBODIMENTS.values():
        if body.robot_type == robot_type:
            return body
    return ARM


def get_embodiment(name: str) -> Embodiment:
    """The embodiment called ``name``; ConfigError listing the known ones otherwise."""
    if name not in EMBODIMENTS:
        raise ConfigError(f"unknown embodiment {name!r}; choose one of {', '.join(EMBODIMENTS)}")
    return EMBODIMENTS[name]


def check_history_length(history: int, what: str = "history H") -> None:
    """ConfigError unless ``history`` is a whole number of frames from 1 to MAX_HISTORY."""
    if isinstance(history, bool) or not isinstance(history, int | np.integer) or \
            not 1 <= history <= MAX_HISTORY:
        raise ConfigError(f"{what} must be a whole number of frames from 1 to {MAX_HISTORY}, "
                          f"got {history!r}")


def check_history_fits(needed: int, available: int, what) -> None:
    """ConfigError unless a model reading ``needed`` frames (``what``: a file or a name) fits in
    the ``available`` frames of o_trans."""
    if needed > available:
        raise ConfigError(f"{what} reads H={needed} frames, more than the H={available} "
                          f"available; pass --history {needed} or more")
