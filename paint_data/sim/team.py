"""One robot of a (mixed) team as its own embodiment sees the environment.

Mixed teams (``EnvConfig.team_embodiments``, e.g. ``("arm", "legs")``): robots of different
embodiments on one payload (the preset's mixed layout, :data:`~paint_data.sim.scene.MIXED_LAYOUTS`).
Rows use a *padded* layout: each o_trans frame is ``frame_dim`` = the widest embodiment's
(36), a robot's own channels first and zeros after; actions are ``action_dim`` = the widest
(9) wide and a robot reads the columns of its own embodiment's action (``legs``: 0:3, the
rest ignored). A policy acts for one embodiment through :meth:`TransportEnv.member`, a view of
the environment as robot k's embodiment sees it, whose ``observation`` / ``padded_action``
convert between the two layouts (:class:`~paint_data.policies.team.TeamPolicy` does this). A
homogeneous team's layout is its embodiment's, unpadded.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from paint_data.sim import spot_constants as spot
from paint_data.sim.observations import critic_slices

__all__ = ["TeamMember", "encode_for"]


class TeamMember:
    """One robot of a (mixed) team as its own embodiment sees the environment: what a policy
    for that robot is built against (:meth:`TransportEnv.member`). Its rows are the robot's
    rows of the team, one per environment; :meth:`observation` and :meth:`padded_action`
    convert between the team's padded rows and the robot's own layout.

    Attributes:
        robot: the robot's index in the team.
        config: :meth:`EnvConfig.member_config` (one robot of this embodiment).
        embodiment: the robot's :class:`~paint_data.sim.embodiment.Embodiment`.
        rows, n: environments (one row each).
        robots: 1 (a policy built on a member acts for one robot).
        action_dim: the embodiment's action width.
        scene: the team's scene, with this robot's grip offset and embodiment.
        dt: control period (s).
    """

    def __init__(self, env, robot: int):
        self.robot = robot
        self.config = env.config.member_config(robot)
        self.embodiment = env.robot_embodiments[robot]
        self.rows = self.n = env.n
        self.robots = 1
        self.action_dim = self.embodiment.action_dim
        self.scene = replace(env.scene, grip_offset_base=env.scene.grip_offsets[robot],
                             embodiment=self.embodiment.name,
                             embodiments=(self.embodiment.name,) * env.robots)
        self.dt = env.dt
        self._team_frame_dim = env.frame_dim
        self._team_action_dim = env.action_dim
        self._base_scale = env.base_scale

    def encode_action(self, base_command: np.ndarray,
                      arm_targets: np.ndarray | None = None) -> np.ndarray:
        """:meth:`TransportEnv.encode_action` in this robot's layout."""
        return encode_for(self.embodiment, base_command, arm_targets, self._base_scale,
                          self.config.arm_scale_rad)

    def critic_slices(self) -> dict[str, slice]:
        """The ``critic`` columns of :meth:`observation`'s output (this robot's o_trans)."""
        o = self.embodiment.o_trans_width(self.config.history)
        return critic_slices(o, self.config.critic_payload_tilt)

    def observation(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """This robot's rows of the team's observation (padded frames) in its own layout: each
        o_trans frame (in ``policy`` and at the start of ``critic``) cut to its channels."""
        h, width, own = self.config.history, self._team_frame_dim, self.embodiment.frame_dim
        out = dict(obs)
        for key in ("policy", "critic"):
            if key in obs:
                value = obs[key]
                frames = value[:, :h * width].reshape(len(value), h, width)[..., :own]
                out[key] = np.concatenate([frames.reshape(len(value), h * own),
                                           value[:, h * width:]], axis=1)
        return out

    def padded_action(self, action: np.ndarray) -> np.ndarray:
        """(n, action_dim) actions of this robot as team rows (zeros in the columns its
        embodiment does not read)."""
        out = np.zeros((len(action), self._team_action_dim))
        out[:, :action.shape[1]] = action
        return out


def encode_for(body, base_command: np.ndarray, arm_targets: np.ndarray | None,
               base_scale: np.ndarray, arm_scale_rad: float) -> np.ndarray:
    """Physical commands (base (k, 3), arm targets (k, 6) rad or None) to embodiment
    ``body``'s normalised actions, clipped to [-1, 1]."""
    a = np.empty((base_command.shape[0], body.action_dim))
    a[:, body.base_command_slice] = base_command / base_scale
    if body.arm_target_slice is not None:
        a[:, body.arm_target_slice] = (arm_targets - spot.ARM_DEFAULT) / arm_scale_rad
    return np.clip(a, -1.0, 1.0)
