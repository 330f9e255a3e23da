"""The high-level (HL) cooperative-transport environment, vectorised over N simulations.

One process steps N copies of the scene with ``mujoco.batch.Batch`` on ``nthread`` threads
(one by default); the LL locomotion policy runs batched inside, on as many threads. Control is
50 Hz: each :meth:`TransportEnv.step` applies the HL action, runs the LL once and advances
physics by 2 x 10 ms.

Teams (``EnvConfig.robots`` = R, 1-4): one payload, R robots at the preset's grasp points
(:func:`~paint_data.sim.scene.grasp_mounts`), each with its own LL, o_trans history and HL
action. Observations and actions are *robot rows*: row ``i * R + k`` is robot k of
environment i, so a policy acting on rows runs R decentralised copies (each row is computed
from that robot's own observation alone). ``rows = N * R``; with R = 1 rows are environments.
The leader acts at the payload's +x end with the intent profile, expressed in the *leader
frame* (robot 0's heading turned back by its mount yaw: the payload's heading while the grasp
holds; robot 0's heading for R = 1) at the centroid of the team's grasp points (the robot's
grasp for R = 1). The ``wrench`` observation of a robot is what its estimator must infer: for
R = 1 the intent itself (as in the paper); in a team, the planar wrench the robot actually
receives through its own grasp (payload on gripper: Fx, Fy in its heading frame, yaw moment
about its grip), measured over the last step.

The observation / action layout is the embodiment's contract (:mod:`paint_data.sim.embodiment`);
for the ``arm`` embodiment:

Action (rows, 9), normalised to [-1, 1] and clipped there:
    [0:3] base command = a * the LL envelope's per-axis maxima (m/s, m/s, rad/s), heading
          frame, then clipped into the envelope (:class:`CommandEnvelope`);
    [3:9] arm joint targets = default arm pose + a * ``arm_scale_rad``, clipped to joint ranges.

Observation groups (dict of float32 arrays):
    ``policy`` (rows, H*18): o_trans, H frames oldest first, each [arm q (6, rad), arm qd
               (6, rad/s), previous arm joint command (6, rad)], with proprioceptive noise.
    ``wrench`` (rows, 3): privileged wrench Fx, Fy (N), tau_z (N·m), heading frame (the
               intent, or in a team the received wrench, see above), with observation noise.
    ``critic`` (rows, H*18 + 3 + 27): noise-free o_trans, true wrench, base twist (vx, vy, wz),
               EE position, velocity, acceleration, payload position, velocity,
               acceleration (relative to the base, heading frame; m, m/s, m/s^2), EE yaw
               relative to the base (rad), payload mass (kg), payload height in the base
               frame (m).

``step`` returns rewards per robot row (rows,) and terminated / truncated per environment
(n,): a team's episode ends when any of its robots falls.

Mixed teams (``EnvConfig.team_embodiments``, e.g. ``("arm", "legs")``): robots of different
embodiments on one payload (the preset's mixed layout, :data:`~paint_data.sim.scene.MIXED_LAYOUTS`).
Rows use a *padded* layout: each o_trans frame is ``frame_dim`` = the widest embodiment's
(36), a robot's own channels first and zeros after; actions are ``action_dim`` = the widest
(9) wide and a robot reads the columns of its own embodiment's action (``legs``: 0:3, the
rest ignored). A policy acts for one embodiment through :meth:`TransportEnv.member`, a view of
the environment as robot k's embodiment sees it, whose ``observation`` / ``padded_action``
convert between the two layouts (:class:`~paint_data.policies.team.TeamPolicy` does this). A
homogeneous team's layout is its embodiment's, unpadded.

The physical state after each step is published as one read-only
:class:`~paint_data.sim.state.TransportState` (``env.snapshot``); nothing outside ``sim/`` reads
the env's private arrays.

Derived quantities MuJoCo computes inside mj_step (site positions, sensors, grasp forces)
describe the state at the start of the last substep, i.e. they lag ``qpos``/``qvel`` by 10 ms.

Randomness: every episode draws its payload mass, initial heading, wrench plan and all of its
per-step noise at reset from its own generator, so an episode is a function of its seed alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from mujoco import batch as mj_batch

from paint_data.assets import ensure_assets
from paint_data.errors import ConfigError, SimulationError
from paint_data.sim import spot_constants as spot
from paint_data.sim.embodiment import check_history_length, get_embodiment
from paint_data.sim.leaders import (
    LeaderConfig,
    LeaderPlan,
    assign_leader_plan,
    leader_wrench,
    reference_at,
    sample_leader_plans,
)
from paint_data.sim.locomotion import CommandEnvelope, Locomotion
from paint_data.sim.math3d import (
    cross,
    quat_mul,
    quat_rotate_inverse,
    tilt_of,
    world_to_heading,
    wrap_angle,
    yaw_of,
)
from paint_data.sim.partner import PartnerConfig, heading_to_world, partner_xfrc
from paint_data.sim.profiles import ProfileConfig, WrenchPlan, sample_plans, wrench_at
from paint_data.sim.rewards import RewardConfig, RewardInputs, compute_rewards
from paint_data.sim.scene import (
    MAX_ROBOTS,
    PayloadConfig,
    Scene,
    build_scene,
    check_grasp_time_constant,
    grasp_mounts,
)
from paint_data.sim.state import TransportState, rotation_to_quat
from paint_data.sim.terrain import TerrainConfig
from paint_data.task import CONTROL_DT_S
from paint_data.validation import (
    MAX_ENVS,
    MAX_WORKERS,
    check_count,
    check_duration,
    check_mass_range,
    check_seed,
)

__all__ = ["EnvConfig", "NoiseConfig", "TransportEnv", "TeamMember", "TERMINATION_REASONS",
           "episode_seed", "env_scene", "encode_for", "TEAM_WRENCHES"]

TERMINATION_REASONS = ("none", "fall", "payload_drop", "unstable", "timeout")
TEAM_WRENCHES = ("received", "leader")
LEADER_MEMORY_STEPS = 16  # perceived states kept: covers the longest reaction delay (0.3 s)
CRITIC_EXTRA_DIM = 3 + 3 + 9 + 9 + 3
BAD_STATE_WARNINGS = [int(mujoco.mjtWarning.mjWARN_BADQPOS), int(mujoco.mjtWarning.mjWARN_BADQVEL),
                      int(mujoco.mjtWarning.mjWARN_BADQACC)]


@dataclass
class NoiseConfig:
    """Domain randomisation of observations (Gaussian, drawn per control step).

    Attributes:
        arm_q_std_rad: noise on the observed o_trans joint positions (rad; the arm's, or the
            legs' for the ``legs`` embodiment).
        arm_qd_std_rad_s: noise on the observed o_trans joint velocities (rad/s).
        force_std_n: noise on the observed partner force, per axis (N).
        torque_std_nm: noise on the observed partner yaw torque (N·m).
    """

    arm_q_std_rad: float = 0.005
    arm_qd_std_rad_s: float = 0.05
    force_std_n: float = 1.0
    torque_std_nm: float = 0.25

    def __post_init__(self) -> None:
        if min(self.arm_q_std_rad, self.arm_qd_std_rad_s, self.force_std_n,
               self.torque_std_nm) < 0:
            raise ConfigError("noise standard deviations must be >= 0")


@dataclass
class EnvConfig:
    """Everything that defines a batch of transport episodes.

    Attributes:
        num_envs: simulations stepped together.
        history: H, frames of arm proprioception in the ``policy`` observation (>= 1).
        episode_seconds: episode length T (s); the wrench profile spans it.
        terrain: ground (kind and parameters).
        payload: box preset and size; its ``mass_kg`` is used when ``mass_range_kg`` is None.
        mass_range_kg: (low, high) payload mass drawn uniformly per episode (kg), or None to
            use ``payload.mass_kg``.
        profile: the partner's intent profile.
        partner: the partner's vertical support.
        leader: who produces the planar intent: ``scripted`` (``profile``, the default and
            the training partner) or a leader whose wrench emerges from tracking a hidden
            path through an impedance (:mod:`paint_data.sim.leaders`).
        rewards: reward weights and constants.
        noise: observation noise.
        envelope: LL command limits (vx forward, vx backward, vy, wz in m/s and rad/s, and the
            combined demand), see :class:`CommandEnvelope`.
        arm_scale_rad: arm action scale around the default pose (rad per unit action).
        initial_yaw_range_rad: the initial heading is drawn from U[-range, range] (rad).
        fall_height_m: base lower than this above the ground ends the episode (m).
        fall_tilt_cos: base up-axis z component below this ends the episode.
        drop_height_m: payload centre lower than this above the ground ends the episode (m).
        drop_tilt_deg: payload tilt beyond this ends the episode (deg).
        seed: base seed; environment i's first episode is episode i of this seed.
        auto_reset: reset finished environments inside :meth:`TransportEnv.step`.
        nthread: CPU threads of the physics batch and of the LL's batched inference (1 keeps
            the env on one core); results are bit-identical at any count
            (:mod:`paint_data.threads`, tested).
        embodiment: the robots' observation / action contract: ``arm`` (the payload in the
            gripper) or ``legs`` (the payload on a base mount, the arm stowed, o_trans from the
            leg joints, base commands only); see :mod:`paint_data.sim.embodiment`.
        robots: R, robots on the payload (1-4), at the payload preset's grasp points.
        team_wrench: what a team robot's privileged ``wrench`` shows: ``received`` (the
            wrench through its own grasp, what its estimator must infer) or ``leader`` (an
            oracle: the leader's intent expressed at its own grasp, heading frame: the force
            F and tau_z + ((p_centroid - p_grip) x F)_z). Ignored for one robot.
        grasp_time_constant_s: time constant of the grasp welds (s): 0.02 holds rigidly (as
            every shipped model was trained); 0.1-0.2 is a compliant grasp that lets teams
            absorb the wrenches their robots exert on each other (README, "Teams").
        team_embodiments: one embodiment name per robot, robot 0 first, for a mixed team
            (e.g. ``("arm", "legs")`` on the ``long`` payload); empty (the default): every
            robot is ``embodiment``. A mixed team sets ``embodiment`` to robot 0's; one that
            names a single embodiment is that homogeneous team.
    """

    num_envs: int = 16
    history: int = 8
    episode_seconds: float = 20.0
    terrain: TerrainConfig = field(default_factory=TerrainConfig)
    payload: PayloadConfig = field(default_factory=PayloadConfig)
    mass_range_kg: tuple[float, float] | None = (0.0, 10.0)
    profile: ProfileConfig = field(default_factory=ProfileConfig)
    partner: PartnerConfig = field(default_factory=PartnerConfig)
    leader: LeaderConfig = field(default_factory=LeaderConfig)
    rewards: RewardConfig = field(default_factory=RewardConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    envelope: tuple[float, float, float, float, float] = (1.0, 1.0, 1.0, 1.0, 2.0)
    arm_scale_rad: float = 0.5
    initial_yaw_range_rad: float = np.pi
    fall_height_m: float = 0.25
    fall_tilt_cos: float = 0.5
    drop_height_m: float = 0.15
    drop_tilt_deg: float = 45.0
    seed: int = 0
    auto_reset: bool = True
    nthread: int = 1
    embodiment: str = "arm"
    robots: int = 1
    team_wrench: str = "received"
    grasp_time_constant_s: float = 0.02
    team_embodiments: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check_count(self.num_envs, "num_envs", 1, MAX_ENVS)
        check_count(self.robots, "robots", 1, MAX_ROBOTS)
        self.team_embodiments = tuple(self.team_embodiments or ())
        if self.team_embodiments:
            for name in self.team_embodiments:
                get_embodiment(name)
            if len(self.team_embodiments) != self.robots:
                raise ConfigError(f"{len(self.team_embodiments)} team embodiments "
                                  f"({', '.join(self.team_embodiments)}) for {self.robots} "
                                  "robots; give one per robot")
            self.embodiment = self.team_embodiments[0]
            if len(set(self.team_embodiments)) == 1:
                self.team_embodiments = ()
        grasp_mounts(self.payload, self.robots, self.team_embodiments)  # the preset holds them
        check_grasp_time_constant(self.grasp_time_constant_s)
        if self.team_wrench not in TEAM_WRENCHES:
            raise ConfigError(f"unknown team_wrench {self.team_wrench!r}; choose "
                              f"{' or '.join(TEAM_WRENCHES)}")
        check_count(self.nthread, "nthread", 1, MAX_WORKERS)
        check_history_length(self.history)
        get_embodiment(self.embodiment)
        check_duration(self.episode_seconds, "episode_seconds")  # at least one control step
        check_seed(self.seed, "seed")
        if self.mass_range_kg is not None:
            check_mass_range(self.mass_range_kg, "mass range")

    @property
    def max_steps(self) -> int:
        return int(round(self.episode_seconds / CONTROL_DT_S))

    @property
    def robot_embodiments(self) -> tuple[str, ...]:
        """Every robot's embodiment name, robot 0 first."""
        return self.team_embodiments or (self.embodiment,) * self.robots

    @property
    def mixed(self) -> bool:
        """A team of more than one embodiment."""
        return bool(self.team_embodiments)

    def member_config(self, robot: int) -> EnvConfig:
        """The config a policy for robot ``robot`` is checked and built against: one robot of
        that robot's embodiment, everything else this config's."""
        return replace(self, embodiment=self.robot_embodiments[robot], team_embodiments=(),
                       robots=1)


@dataclass
class EnvState:
    """Episode state carried between steps: (n, ...) per environment, (rows, ...) per robot."""

    rngs: list[np.random.Generator]
    step: np.ndarray  # (n,) control steps taken in the episode
    episode_seed: np.ndarray  # (n,) seed of the current episode
    mass_kg: np.ndarray  # (n,) simulated payload mass
    plan: WrenchPlan
    noise: np.ndarray  # (n, max_steps + 1, R, frame_dim + 3) standard-normal draws
    history: np.ndarray  # (rows, H, frame_dim) noise-free proprioceptive frames
    noisy_history: np.ndarray  # (rows, H, frame_dim) the same with observation noise
    action: np.ndarray  # (rows, action_dim) last normalised HL action
    joint_command: np.ndarray  # (rows, 18) last leg (the LL's) and arm joint targets (rad)
    prev_vel: np.ndarray  # (rows, 2, 3) last EE and payload velocities, heading frame
    acc: np.ndarray  # (rows, 2, 3) EE and payload accelerations over the last step
    prev_qvel: np.ndarray  # (rows, 6) arm joint velocities, for joint accelerations
    target_z: np.ndarray  # (n,) partner handle target height above ground (m)
    leader: LeaderPlan | None = None  # emergent leaders: parameters and hidden reference
    leader_noise: np.ndarray | None = None  # (n, max_steps + 1, 3) tremor draws
    leader_start: np.ndarray | None = None  # (n, 3) handle x, y (m) and payload yaw at start
    leader_seen: np.ndarray | None = None  # (n, B, 6) what the leader perceived, newest last
    leader_intent: np.ndarray | None = None  # (n, 3) intent the next step applies
    leader_reference: np.ndarray | None = None  # (n, 3) reference x, y (m), heading (rad)


class TransportEnv:
    """N cooperative-transport simulations with the LL inside; see the module docstring.

    Attributes:
        config: the :class:`EnvConfig`.
        embodiment: the observation / action contract (:mod:`paint_data.sim.embodiment`);
            None in a mixed team (each robot's is in ``robot_embodiments``, and policies act
            through :meth:`member`).
        robot_embodiments: every robot's embodiment, robot 0 first.
        frame_dim: width of one o_trans frame (a mixed team's: the widest embodiment's).
        action_dim: width of one robot row's action (a mixed team's: the widest).
        n: environments.
        robots: R, robots per environment.
        rows: n * R, the rows of observations and actions (robot k of environment i is row
            i * R + k).
        dt: control period (s).
        scene: the compiled scene (model, initial pose, terrain).
        state: the per-episode bookkeeping (seeds, wrench plans, histories); read the
            physical state through :attr:`snapshot`.
    """

    def __init__(self, config: EnvConfig | None = None, scene: Scene | None = None):
        self.config = config = config or EnvConfig()
        self.robot_embodiments = tuple(get_embodiment(n) for n in config.robot_embodiments)
        self.mixed = config.mixed
        self.embodiment = None if self.mixed else self.robot_embodiments[0]
        self.frame_dim = max(body.frame_dim for body in self.robot_embodiments)
        self.action_dim = max(body.action_dim for body in self.robot_embodiments)
        assets = ensure_assets()
        self.scene = scene or env_scene(config, assets)
        if self.scene.n_robots != config.robots:
            raise ConfigError(f"the scene holds {self.scene.n_robots} robots, the config "
                              f"{config.robots}")
        if self.scene.embodiments != config.robot_embodiments:
            raise ConfigError(f"the scene was built for the {'+'.join(self.scene.embodiments)!r} "
                              f"embodiment, the config asks for "
                              f"{'+'.join(config.robot_embodiments)!r}")
        self.model = model = self.scene.model
        self.n = n = config.num_envs
        self.robots = r = config.robots
        self.rows = n * r
        self.dt = CONTROL_DT_S
        self.envelope = CommandEnvelope(*config.envelope)
        self.base_scale = self.envelope.scale
        self.locomotion = Locomotion(assets.locomotion_onnx, self.rows, config.nthread)

        self.batch = mj_batch.Batch(model, nsim=n, nthread=config.nthread)
        b = self.batch
        self._qpos, self._qvel = b.bind("qpos"), b.bind("qvel")
        self._ctrl, self._xfrc = b.bind("ctrl"), b.bind("xfrc_applied")
        self._qacc_warmstart = b.bind("qacc_warmstart")
        self._time = b.bind("time")
        self._site_xpos, self._site_xmat = b.bind("site_xpos"), b.bind("site_xmat")
        self._xipos, self._xmat = b.bind("xipos"), b.bind("xmat")
        self._sensordata, self._cfrc_ext = b.bind("sensordata"), b.bind("cfrc_ext")
        self._subtree_com, self._act_force = b.bind("subtree_com"), b.bind("actuator_force")
        self._mass = b.expand("body_mass")
        self._inertia = b.expand("body_inertia")

        # Per-robot model indices, (R, ...): fancy indexing gives (n, R, ...) arrays.
        sc, robots = self.scene, range(r)
        self._joint_q = np.stack([sc.qpos_indices(k, spot.ACTUATED_JOINTS) for k in robots])
        self._joint_qd = np.stack([sc.dof_indices(k, spot.ACTUATED_JOINTS) for k in robots])
        self._arm_q, self._arm_qd = self._joint_q[:, 12:18], self._joint_qd[:, 12:18]
        # Robots grouped by embodiment (one group unless mixed): robot indices, and the
        # model indices of the joints their o_trans frames read.
        self._groups = []
        for body in dict.fromkeys(self.robot_embodiments):
            members = np.array([k for k in robots if self.robot_embodiments[k] is body])
            self._groups.append((body, members,
                                 np.stack([sc.qpos_indices(k, body.proprio_joints)
                                           for k in members]),
                                 np.stack([sc.dof_indices(k, body.proprio_joints)
                                           for k in members]),
                                 # the "prev_cmd" channels: the frame joints' targets, of 18
                                 np.array([spot.ACTUATED_JOINTS.index(j)
                                           for j in body.proprio_joints])))
        self._noise_dim = self.frame_dim + 3  # per robot and step: the frame, then the wrench
        row_bodies = [self.robot_embodiments[k % r] for k in range(self.rows)]
        # (rows, 6) the arm targets each row starts from (and keeps, without arm targets)
        self._row_arm_pose = np.array([body.arm_pose for body in row_bodies])
        self._row_has_arm = np.array([body.arm_target_slice is not None for body in row_bodies])
        self._actuators = np.stack([sc.actuator_indices(k, spot.ACTUATED_JOINTS)
                                    for k in robots])
        self._arm_actuators = self._actuators[:, 12:18]
        self._base_body = np.array([model.body(f"r{k}/{spot.BASE_BODY}").id for k in robots])
        base_q = np.array([model.joint(f"r{k}/base").qposadr[0] for k in robots])
        base_qd = np.array([model.joint(f"r{k}/base").dofadr[0] for k in robots])
        self._base_pos_q = base_q[:, None] + np.arange(3)
        self._base_quat_q = base_q[:, None] + np.arange(3, 7)
        self._base_lin_qd = base_qd[:, None] + np.arange(3)
        self._base_ang_qd = base_qd[:, None] + np.arange(3, 6)
        self._base_q = base_q
        payload_joint = model.joint("payload")
        self._payload_q = payload_joint.qposadr[0]
        self._payload_qd = payload_joint.dofadr[0]
        self._payload_body = model.body("payload").id
        self._gripper_body = np.array([model.body(f"r{k}/{sc.carrier_body_of(k)}").id
                                       for k in robots])
        self._root_body = model.body_rootid[self._gripper_body]
        self._grip_site = np.array([model.site(f"r{k}/grip").id for k in robots])
        self._site = {name: model.site(name).id for name in ("payload/partner", "payload/com")}
        self._sensor = {name: slice(model.sensor(name).adr[0], model.sensor(name).adr[0] + 3)
                        for name in ("payload/linvel", "payload/partner_linvel")}
        self._grip_sensor = np.stack([model.sensor(f"r{k}/grip_linvel").adr[0] + np.arange(3)
                                      for k in robots])
        self._leader_yaw_offset = sc.mounts[0].yaw
        self._unit_inertia = model.body_inertia[self._payload_body] / model.body_mass[
            self._payload_body]
        lo, hi = model.actuator_ctrlrange[self._arm_actuators[0]].T
        self._arm_limits = (lo, hi)
        self._handle_height0 = sc.init_qpos[self._payload_q + 2]  # grasp plane height at start
        self.state: EnvState | None = None
        self._bad_counts = np.zeros(n, dtype=np.int64)
        # Derived quantities of the current state (per robot row), refreshed after each step
        # and reset.
        self._twist = np.zeros((self.rows, 3))
        self._kinematics = ((np.zeros((self.rows, 3)),) * 2,) * 2
        self._payload_height = np.zeros(self.rows)
        self._received = np.zeros((self.rows, 3))
        self._snapshot: TransportState | None = None  # built on first read after a change
        self._substep = {name: np.zeros((n,) + getattr(self, f"_{name}")[0].shape) for name in
                         ("qpos", "qvel", "qacc_warmstart", "ctrl", "time")}
        self._substep["payload_xfrc"] = np.zeros((n, 6))

    # ------------------------------------------------------------------ actions
    def decode_action(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Map (rows, action_dim) normalised actions to (base command (rows, 3), arm targets
        (rows, 6) rad); an embodiment without arm targets keeps its arm at the stow pose."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        if self.mixed:  # padded rows: base command first for every embodiment
            base = self.envelope.clip(a[:, 0:3] * self.base_scale)
            rows = self._row_index(a.shape[0])
            arm = np.clip(spot.ARM_DEFAULT + a[:, 3:9] * self.config.arm_scale_rad,
                          *self._arm_limits)
            return base, np.where(self._row_has_arm[rows, None], arm, self._row_arm_pose[rows])
        body = self.embodiment
        base = self.envelope.clip(a[:, body.base_command_slice] * self.base_scale)
        if body.arm_target_slice is None:
            return base, np.tile(body.arm_pose, (a.shape[0], 1))
        arm = np.clip(spot.ARM_DEFAULT + a[:, body.arm_target_slice] * self.config.arm_scale_rad,
                      *self._arm_limits)
        return base, arm

    def encode_action(self, base_command: np.ndarray,
                      arm_targets: np.ndarray | None = None) -> np.ndarray:
        """Inverse of :meth:`decode_action` (before clipping): physical commands to actions
        (``arm_targets`` ignored, and may be None, for an embodiment without arm targets)."""
        if not self.mixed:
            return encode_for(self.embodiment, base_command, arm_targets, self.base_scale,
                              self.config.arm_scale_rad)
        a = np.empty((base_command.shape[0], self.action_dim))  # padded rows
        rows = self._row_index(a.shape[0])
        a[:, 0:3] = base_command / self.base_scale
        arm = (np.zeros((a.shape[0], 6)) if arm_targets is None
               else (arm_targets - spot.ARM_DEFAULT) / self.config.arm_scale_rad)
        a[:, 3:9] = np.where(self._row_has_arm[rows, None], arm, 0.0)
        return np.clip(a, -1.0, 1.0)

    def _row_index(self, count: int) -> np.ndarray:
        """Indices into the per-row tables (``_row_has_arm``, ``_row_arm_pose``) of a batch of
        ``count`` action rows: a full batch is rows 0 .. rows-1; a longer one repeats them."""
        return np.arange(count) % self.rows

    def member(self, robot: int) -> TeamMember:
        """Robot ``robot``'s view of the environment: its embodiment's contract, one row per
        environment (what a policy for that robot is built against; see the module
        docstring on mixed teams)."""
        if not 0 <= robot < self.robots:
            raise ConfigError(f"robot {robot} is not in this team of {self.robots} (0 .. "
                              f"{self.robots - 1})")
        return TeamMember(self, robot)

    def robot_rows(self, env_ids) -> np.ndarray:
        """The robot rows (``i * R + k``, k = 0 .. R-1) of environments ``env_ids``."""
        ids = np.asarray(env_ids, dtype=int).reshape(-1)
        return (ids[:, None] * self.robots + np.arange(self.robots)).reshape(-1)

    def per_robot(self, values: np.ndarray) -> np.ndarray:
        """(rows, ...) robot-row values as (n, R, ...)."""
        return values.reshape((self.n, self.robots) + values.shape[1:])

    # ------------------------------------------------------------------ reset
    def reset(self, seed: int | None = None, first_episode: int = 0) -> dict[str, np.ndarray]:
        """Reset every environment; environment i starts episode ``first_episode + i`` of
        ``seed`` (seeded by :func:`episode_seed`: the episode ``collect`` records under that
        number)."""
        seed = self.config.seed if seed is None else seed
        n, h, rows = self.n, self.config.history, self.rows
        seeds = [episode_seed(seed, first_episode + i) for i in range(n)]
        # A template plan only fixes array shapes; reset_envs draws the real ones.
        plan = sample_plans(self.config.profile, self.config.episode_seconds,
                            [np.random.default_rng(0)])
        self.state = EnvState(
            rngs=[np.random.default_rng(s) for s in seeds], step=np.zeros(n, int),
            episode_seed=np.array(seeds),
            mass_kg=np.zeros(n), plan=_tile_plan(plan, n),
            noise=np.zeros((n, self.config.max_steps + 1, self.robots, self._noise_dim)),
            history=np.zeros((rows, h, self.frame_dim)),
            noisy_history=np.zeros((rows, h, self.frame_dim)),
            action=np.zeros((rows, self.action_dim)),
            joint_command=np.zeros((rows, 18)),
            prev_vel=np.zeros((rows, 2, 3)), acc=np.zeros((rows, 2, 3)),
            prev_qvel=np.zeros((rows, 6)), target_z=np.zeros(n))
        if self.config.leader.emergent:
            st = self.state
            st.leader = sample_leader_plans(self.config.leader, self.config.episode_seconds,
                                            self.dt, [np.random.default_rng(0)] * n)
            st.leader_noise = np.zeros((n, self.config.max_steps + 1, 3))
            st.leader_start = np.zeros((n, 3))
            st.leader_seen = np.zeros((n, LEADER_MEMORY_STEPS, 6))
            st.leader_intent, st.leader_reference = np.zeros((n, 3)), np.zeros((n, 3))
        self.reset_envs(np.arange(n))
        return self.observe()

    def reset_envs(self, ids: np.ndarray, episode_seeds: np.ndarray | None = None) -> None:
        """Start new episodes in environments ``ids``, optionally from explicit seeds."""
        st, cfg = self.state, self.config
        ids = np.asarray(ids, dtype=int)
        if ids.size == 0:
            return
        if episode_seeds is not None:
            for i, s in zip(ids, episode_seeds):
                st.rngs[i] = np.random.default_rng(int(s))
            st.episode_seed[ids] = episode_seeds
        rngs = [st.rngs[i] for i in ids]
        if cfg.mass_range_kg is None:
            mass = np.full(ids.size, cfg.payload.sim_mass_kg)
        else:
            mass = np.array([r.uniform(*cfg.mass_range_kg) for r in rngs])
        mass = np.maximum(mass, PayloadConfig(mass_kg=0.0).sim_mass_kg)
        yaw = np.array([r.uniform(-cfg.initial_yaw_range_rad, cfg.initial_yaw_range_rad)
                        for r in rngs])
        plan = sample_plans(cfg.profile, cfg.episode_seconds, rngs)
        width = self._noise_dim
        noise = np.stack([r.standard_normal((cfg.max_steps + 1, self.robots * width))
                          for r in rngs]).reshape(ids.size, cfg.max_steps + 1, self.robots, width)

        st.mass_kg[ids] = mass
        self._mass[ids, self._payload_body] = mass
        self._inertia[ids, self._payload_body] = mass[:, None] * self._unit_inertia
        _assign_plan(st.plan, ids, plan)
        st.noise[ids] = noise
        st.step[ids] = 0
        self._qpos[ids] = _rotated_qpos(self.scene.init_qpos, yaw,
                                        (*self._base_q, self._payload_q))
        self._qvel[ids] = 0.0
        self._qacc_warmstart[ids] = 0.0
        self._xfrc[ids] = 0.0
        self._time[ids] = 0.0
        targets = np.stack([np.concatenate([spot.STANDING_LEGS, body.arm_pose,
                                            [spot.GRIPPER_CLOSED]])
                            for body in self.robot_embodiments])  # (R, 19)
        self._ctrl[np.ix_(ids, self._actuators.ravel())] = targets.ravel()
        rows = self.robot_rows(ids)
        st.joint_command[rows] = np.tile(targets[:, :18], (ids.size, 1))
        self.batch.set_const(ids)
        self.batch.forward(ids)
        self._keep_substep_state(ids)
        self.locomotion.reset(rows)

        st.action[rows] = 0.0
        st.prev_qvel[rows] = 0.0
        self._refresh_derived()
        (_, ee_vel), (_, payload_vel) = self._kinematics
        st.prev_vel[rows, 0], st.prev_vel[rows, 1] = ee_vel[rows], payload_vel[rows]
        st.acc[rows] = 0.0
        st.target_z[ids] = self._handle_height0
        frame, noisy = self._proprio_frame(ids)
        st.history[rows] = frame[:, None, :]  # padded with the first frame, like lerobot
        st.noisy_history[rows] = noisy[:, None, :]
        if cfg.leader.emergent:  # drawn after everything else: scripted episodes unchanged
            assign_leader_plan(st.leader, ids, sample_leader_plans(
                cfg.leader, cfg.episode_seconds, self.dt, rngs))
            st.leader_noise[ids] = np.stack([r.standard_normal((cfg.max_steps + 1, 3))
                                             for r in rngs])
            seen = self._leader_perception()[ids]
            st.leader_start[ids] = seen[:, [0, 1, 4]]
            st.leader_seen[ids] = seen[:, None, :]
            self._update_leader(ids)
        self._snapshot = None

    # ------------------------------------------------------------------ step
    def step(self, action: np.ndarray, active: np.ndarray | None = None):
        """Advance all environments (or the ``active`` (n,) bool subset) one 50 Hz step.

        Args:
            action: (rows, action_dim) normalised actions, one row per robot.
            active: (n,) bool environments to step, or None for all.

        Inactive environments keep their physics state and episode clock; their rows of the
        returned arrays are meaningless (collection uses this to idle finished slots).

        Returns:
            obs: observation groups after the step (fresh episodes for those reset).
            reward: (rows,) total reward per robot.
            terminated: (n,) bool, a robot fell, the payload dropped or the simulation went
                unstable.
            truncated: (n,) bool, reached ``episode_seconds``.
            info: ``reward_terms`` {name: (rows,)}, ``termination_reason`` (n,) int codes into
                TERMINATION_REASONS, ``fell`` (n, R) bool which robots fell, ``wrench`` (n, 3)
                the leader's intent applied this step (leader frame), ``base_command``,
                ``arm_command`` (rows, ...), ``command`` (rows, action_dim) the physical
                command in the action's layout (base, then arm targets when the embodiment
                has them), ``episode_step``, ``mass_kg``.
        """
        st, cfg = self.state, self.config
        if st is None:
            raise RuntimeError("call reset() before step()")
        action = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        base_cmd, arm_cmd = self.decode_action(action)
        t = st.step * self.dt
        wrench = st.leader_intent.copy() if cfg.leader.emergent else wrench_at(st.plan, t)
        robot_wrench = self._privileged_wrench(wrench)  # what each robot's `wrench` showed

        qpos, qvel = self._qpos, self._qvel
        rows = self.rows
        _, base_quat = self._base_pose_rows()
        handle = self._site_xpos[:, self._site["payload/partner"]]
        ground = self.scene.terrain.height_at(handle[:, :2])
        self._xfrc[:, self._payload_body] = partner_xfrc(
            cfg.partner, wrench, self._leader_yaw(), handle,
            self._sensordata[:, self._sensor["payload/partner_linvel"]][:, 2],
            ground + st.target_z, self._xipos[:, self._payload_body], st.mass_kg,
            self._site_xpos[:, self._grip_site].mean(axis=1))

        obs_ll = self.locomotion.observe(
            qpos[:, self._joint_q].reshape(rows, -1), qvel[:, self._joint_qd].reshape(rows, -1),
            base_quat, qvel[:, self._base_lin_qd].reshape(rows, 3),
            qvel[:, self._base_ang_qd].reshape(rows, 3), base_cmd, arm_cmd)
        targets = self.locomotion.targets(obs_ll, arm_cmd)
        self._ctrl[:, self._actuators] = self.per_robot(targets)

        unstable = np.zeros(self.n, bool)
        ids = None if active is None else np.flatnonzero(active)
        # Two calls instead of one, to keep the state MuJoCo derives the published quantities
        # from (the start of the last substep) for exact replay; the same mj_step calls.
        for substeps in (spot.N_SUBSTEPS - 1, 1):
            if substeps == 1:
                self._keep_substep_state(ids)
            try:
                self.batch.step(ids=ids, nstep=substeps)
            except mj_batch.SimulationError as error:
                unstable[error.ids] = True
        # MuJoCo resets a simulation whose state blew up (NaN, Inf, huge values) and counts a
        # warning: catch those silent resets too.
        bad_counts = self.batch.warning[:, BAD_STATE_WARNINGS, 1].sum(axis=1)
        unstable |= bad_counts > self._bad_counts
        self._bad_counts = bad_counts.copy()
        unstable |= ~np.isfinite(qpos).all(axis=1) | ~np.isfinite(qvel).all(axis=1)
        unstable |= np.abs(qvel).max(axis=1) > 100.0

        st.step += 1 if active is None else active.astype(int)
        self._refresh_derived()
        (_, ee_vel), (_, payload_vel) = self._kinematics
        velocities = np.stack([ee_vel, payload_vel], axis=1)
        st.acc[:] = (velocities - st.prev_vel) / self.dt
        st.prev_vel[:] = velocities
        reward_inputs, reasons, fell = self._evaluate(action, st.action, robot_wrench, unstable)
        terminated = reasons != 0
        truncated = (st.step >= cfg.max_steps) & ~terminated
        reward, terms = compute_rewards(reward_inputs, cfg.rewards, self.dt)
        reasons = np.where(truncated, TERMINATION_REASONS.index("timeout"), reasons)

        st.action[:] = action
        st.joint_command[:] = targets[:, :18]
        frame, noisy = self._proprio_frame()
        _push(st.history, frame)
        _push(st.noisy_history, noisy)
        if cfg.leader.emergent:
            moved = np.arange(self.n) if active is None else np.flatnonzero(active)
            st.leader_seen[moved, :-1] = st.leader_seen[moved, 1:]
            st.leader_seen[moved, -1] = self._leader_perception()[moved]
            self._update_leader(moved)

        info = {"reward_terms": terms, "termination_reason": reasons, "fell": fell,
                "wrench": wrench, "base_command": base_cmd, "arm_command": arm_cmd,
                "command": (base_cmd if self.action_dim == 3
                            else np.concatenate([base_cmd, arm_cmd], axis=1)),
                "episode_step": st.step.copy(), "mass_kg": st.mass_kg.copy()}
        self._snapshot = None
        done = np.flatnonzero(terminated | truncated)
        if cfg.auto_reset and done.size:
            self.reset_envs(done)
        return self.observe(), reward, terminated, truncated, info

    # ------------------------------------------------------------------ internals
    def _proprio_frame(self, ids=None) -> tuple[np.ndarray, np.ndarray]:
        """The current o_trans frame of every robot row of environments ``ids`` (all when
        None), (k * R, frame_dim), noise-free and noisy: the embodiment's joint positions,
        velocities and previous commands (arm targets, or for ``legs`` the LL's leg targets)."""
        st, nc = self.state, self.config.noise
        envs = np.arange(self.n) if ids is None else np.asarray(ids, dtype=int)
        step = np.minimum(st.step[envs], self.config.max_steps)
        # each embodiment group's frames into its robots' rows (a mixed team's padded)
        frame = np.zeros((envs.size, self.robots, self.frame_dim))
        noisy = np.zeros_like(frame)
        for body, members, frame_q, frame_qd, frame_command in self._groups:
            q = self._qpos[envs][:, frame_q]  # (k, R_g, joints)
            qd = self._qvel[envs][:, frame_qd]
            command = st.joint_command[self.robot_rows(envs)].reshape(
                envs.size, self.robots, -1)[:, members][..., frame_command]
            eps = st.noise[envs, step][:, members]  # (k, R_g, frame_dim + 3)
            joints = q.shape[-1]
            own = np.concatenate([q, qd, command], axis=-1)
            frame[:, members, :body.frame_dim] = own  # a copy: the noise below is the noisy's
            own[..., :joints] += nc.arm_q_std_rad * eps[..., :joints]
            own[..., joints:2 * joints] += nc.arm_qd_std_rad_s * eps[..., joints:2 * joints]
            noisy[:, members, :body.frame_dim] = own
        return (frame.reshape(-1, self.frame_dim), noisy.reshape(-1, self.frame_dim))

    def _refresh_derived(self) -> None:
        """Recompute the cached twist, kinematics, payload height and received wrench of every
        robot row."""
        self._twist = self._compute_base_twist()
        self._kinematics = self._relative_kinematics()
        self._payload_height = self._compute_payload_height()
        if self.robots > 1:
            self._received = self._received_wrench()

    def _base_pose_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """(rows, 3) base positions and (rows, 4) orientations."""
        qpos = self._qpos
        return (qpos[:, self._base_pos_q].reshape(self.rows, 3),
                qpos[:, self._base_quat_q].reshape(self.rows, 4))

    def _leader_yaw(self) -> np.ndarray:
        """(n,) heading of the leader frame (rad): robot 0's heading less its mount yaw."""
        return yaw_of(self._qpos[:, self._base_quat_q[0]]) - self._leader_yaw_offset

    def _relative_kinematics(self):
        """EE and payload (position, velocity) relative to the base, heading frame, (rows, 3)
        each."""
        rows = self.rows
        base_pos, base_quat = self._base_pose_rows()
        yaw = yaw_of(base_quat)
        base_vel = self._qvel[:, self._base_lin_qd].reshape(rows, 3)
        sites, sensors = self._site_xpos, self._sensordata
        payload_pos = np.repeat(sites[:, self._site["payload/com"]], self.robots, axis=0)
        payload_vel = np.repeat(sensors[:, self._sensor["payload/linvel"]], self.robots, axis=0)
        ee_pos = world_to_heading(sites[:, self._grip_site].reshape(rows, 3) - base_pos, yaw)
        pl_pos = world_to_heading(payload_pos - base_pos, yaw)
        ee_vel = world_to_heading(sensors[:, self._grip_sensor].reshape(rows, 3) - base_vel, yaw)
        pl_vel = world_to_heading(payload_vel - base_vel, yaw)
        return (ee_pos, ee_vel), (pl_pos, pl_vel)

    def _compute_base_twist(self) -> np.ndarray:
        rows = self.rows
        _, quat = self._base_pose_rows()
        vel = world_to_heading(self._qvel[:, self._base_lin_qd].reshape(rows, 3), yaw_of(quat))
        yaw_rate = _world_yaw_rate(self._xmat[:, self._base_body].reshape(rows, 3, 3),
                                   self._qvel[:, self._base_ang_qd].reshape(rows, 3))
        return np.concatenate([vel[:, :2], yaw_rate[:, None]], axis=1)

    def _compute_payload_height(self) -> np.ndarray:
        base_pos, quat = self._base_pose_rows()
        payload = np.repeat(self._site_xpos[:, self._site["payload/com"]], self.robots, axis=0)
        return quat_rotate_inverse(quat, payload - base_pos)[:, 2]

    def _grasp_wrench(self) -> np.ndarray:
        """(n, R, 6) force (N) and torque about the grip site (N·m) each gripper exerts on the
        payload, world frame (from the weld constraint, via ``cfrc_ext``)."""
        cfrc = self._cfrc_ext[:, self._gripper_body]  # on the gripper: [torque, force] at com
        force_on_gripper = cfrc[..., 3:]
        point = self._site_xpos[:, self._grip_site]
        com = self._subtree_com[:, self._root_body]
        torque_on_gripper = cfrc[..., :3] + cross(com - point, force_on_gripper)
        return -np.concatenate([force_on_gripper, torque_on_gripper], axis=-1)

    def _received_wrench(self) -> np.ndarray:
        """(rows, 3) the planar wrench each robot receives through its grasp: the payload's
        force on the gripper Fx, Fy (N, the robot's heading frame) and yaw moment about the
        grip (N·m)."""
        on_gripper = -self._grasp_wrench().reshape(self.rows, 6)
        _, quat = self._base_pose_rows()
        force = world_to_heading(on_gripper[:, :3], yaw_of(quat))
        return np.concatenate([force[:, :2], on_gripper[:, 5:6]], axis=1)

    def _privileged_wrench(self, intent: np.ndarray | None = None) -> np.ndarray:
        """(rows, 3) the noise-free ``wrench`` observation: the intent the next step applies
        (R = 1; ``intent`` when the caller has it) or each robot's received wrench (teams)."""
        intent = self._next_intent() if intent is None else intent
        if self.robots == 1:
            return intent.copy()
        if self.config.team_wrench == "received":
            return self._received.copy()
        force = np.zeros((self.n, 3))
        force[:, :2] = heading_to_world(intent[:, :2], self._leader_yaw())
        grips = self._site_xpos[:, self._grip_site]  # (n, R, 3)
        arm = grips.mean(axis=1, keepdims=True) - grips
        torque = intent[:, None, 2] + cross(arm, force[:, None, :])[..., 2]
        _, quat = self._base_pose_rows()
        heading = world_to_heading(np.repeat(force, self.robots, axis=0), yaw_of(quat))
        return np.concatenate([heading[:, :2], torque.reshape(-1, 1)], axis=1)

    def _evaluate(self, action, prev_action, wrench, unstable):
        cfg, st = self.config, self.state
        qpos, qvel = self._qpos, self._qvel
        base_pos, quat = self._base_pose_rows()
        up_z = 1.0 - 2.0 * (quat[:, 1] ** 2 + quat[:, 2] ** 2)
        ground = self.scene.terrain.height_at(base_pos[:, :2])
        payload_com = self._site_xpos[:, self._site["payload/com"]]
        payload_quat = qpos[:, self._payload_q + 3:self._payload_q + 7]
        payload_tilt = tilt_of(payload_quat)  # rad, (n,)
        fell = self.per_robot((base_pos[:, 2] - ground < cfg.fall_height_m)
                              | (up_z < cfg.fall_tilt_cos))
        dropped = ((payload_com[:, 2] - self.scene.terrain.height_at(payload_com[:, :2])
                    < cfg.drop_height_m)
                   | (payload_tilt > np.deg2rad(cfg.drop_tilt_deg)))
        reasons = np.select([unstable, fell.any(axis=1), dropped], [3, 1, 2], default=0)

        twist = self._twist.copy()  # copies: the NaN guard below writes into them
        arm_qvel = qvel[:, self._arm_qd].reshape(self.rows, -1)  # joint terms: the arm
        joint_acc = (arm_qvel - st.prev_qvel) / self.dt
        st.prev_qvel[:] = arm_qvel
        row_terminated = np.repeat(reasons != 0, self.robots)
        inputs = RewardInputs(
            wrench=wrench, base_lin_vel=twist[:, :2], base_yaw_rate=twist[:, 2],
            payload_height=self._payload_height.copy(),
            joint_torque=self._act_force[:, self._arm_actuators].reshape(self.rows, -1),
            joint_vel=arm_qvel, joint_acc=joint_acc, action=action, prev_action=prev_action,
            terminated=row_terminated, arm_q=qpos[:, self._arm_q].reshape(self.rows, -1),
            arm_default=(self._row_arm_pose if self.mixed else self.embodiment.arm_pose),
            payload_tilt=np.repeat(payload_tilt, self.robots))
        row_unstable = np.repeat(unstable, self.robots)
        if row_unstable.any():  # keep NaNs out of rewards and observations of dead episodes
            for name in ("base_lin_vel", "joint_torque", "joint_vel", "joint_acc", "arm_q"):
                value = getattr(inputs, name)
                value[row_unstable] = np.nan_to_num(value[row_unstable], nan=0.0, posinf=0.0,
                                                    neginf=0.0)
            inputs.base_yaw_rate[row_unstable] = 0.0
            inputs.payload_height[row_unstable] = 0.0
            inputs.payload_tilt[row_unstable] = 0.0
        return inputs, reasons, fell

    def observe(self) -> dict[str, np.ndarray]:
        """Observation groups for the current state (see the module docstring)."""
        st, nc = self.state, self.config.noise
        rows = self.rows
        step = np.minimum(st.step, self.config.max_steps)
        true_wrench = self._privileged_wrench()
        frame_dim = self.frame_dim
        eps = st.noise[np.arange(self.n), step, :, frame_dim:frame_dim + 3].reshape(rows, 3)
        noisy_wrench = true_wrench + eps * np.array([nc.force_std_n, nc.force_std_n,
                                                     nc.torque_std_nm])
        (ee_pos, ee_vel), (pl_pos, pl_vel) = self._kinematics
        ee_acc, pl_acc = st.acc[:, 0], st.acc[:, 1]
        _, base_quat = self._base_pose_rows()
        ee_yaw = self._grip_yaw(yaw_of(base_quat))
        critic = np.concatenate([
            st.history.reshape(rows, -1), true_wrench, self._twist, ee_pos, ee_vel, ee_acc,
            pl_pos, pl_vel, pl_acc, ee_yaw[:, None],
            np.repeat(st.mass_kg, self.robots)[:, None], self._payload_height[:, None]], axis=1)
        obs = {"policy": st.noisy_history.reshape(rows, -1), "wrench": noisy_wrench,
               "critic": critic}
        return {k: np.nan_to_num(v).astype(np.float32) for k, v in obs.items()}

    def _grip_yaw(self, base_yaw: np.ndarray) -> np.ndarray:
        """(rows,) grip-site yaw relative to the base heading (rad)."""
        grip_rot = self._site_xmat[:, self._grip_site].reshape(self.rows, 3, 3)
        return wrap_angle(np.arctan2(grip_rot[:, 1, 0], grip_rot[:, 0, 0]) - base_yaw)

    def restore(self, sim: dict[str, np.ndarray], mass_kg: np.ndarray) -> None:
        """Put environments ``0 .. k-1`` into ``k`` recorded simulator states, simulating
        nothing (exact replay): afterwards :attr:`snapshot` holds the physical state each had.

        Args:
            sim: the snapshot's simulator fields of the recorded frames, (k, ...) each:
                ``qpos``, ``qvel``, ``substep_qpos``, ``substep_qvel``,
                ``substep_qacc_warmstart``, ``substep_ctrl``, ``substep_payload_xfrc``,
                ``substep_time``.
            mass_kg: (k,) the payload mass of each frame's episode.

        The episode bookkeeping (intent plan, histories) is not restored: the snapshot's
        ``intent`` and ``hl_frame`` are meaningless after a restore.
        """
        if self.state is None:
            self.reset()
        k = len(mass_kg)
        if k > self.n:
            raise SimulationError(f"cannot restore {k} states into {self.n} environments")
        ids = np.arange(k)
        mass = np.asarray(mass_kg, dtype=np.float64)
        self.state.mass_kg[ids] = mass
        self._mass[ids, self._payload_body] = mass
        self._inertia[ids, self._payload_body] = mass[:, None] * self._unit_inertia
        self.batch.set_const(ids)
        self._qpos[ids] = sim["substep_qpos"]
        self._qvel[ids] = sim["substep_qvel"]
        self._qacc_warmstart[ids] = sim["substep_qacc_warmstart"]
        self._ctrl[ids] = sim["substep_ctrl"]
        self._xfrc[ids] = 0.0
        self._xfrc[ids, self._payload_body] = sim["substep_payload_xfrc"]
        self._time[ids] = np.reshape(sim["substep_time"], -1)
        self.batch.forward(ids)  # the derived quantities of the last substep's start
        self._keep_substep_state(ids)
        self._qpos[ids] = sim["qpos"]
        self._qvel[ids] = sim["qvel"]
        self._refresh_derived()
        self._snapshot = None

    def _keep_substep_state(self, ids) -> None:
        """Copy the state the next derived quantities will be computed from."""
        rows = slice(None) if ids is None else ids
        sub = self._substep
        sub["qpos"][rows] = self._qpos[rows]
        sub["qvel"][rows] = self._qvel[rows]
        sub["qacc_warmstart"][rows] = self._qacc_warmstart[rows]
        sub["ctrl"][rows] = self._ctrl[rows]
        sub["payload_xfrc"][rows] = self._xfrc[rows, self._payload_body]
        sub["time"][rows] = self._time[rows]

    def _next_intent(self) -> np.ndarray:
        """(n, 3) the intent the next step applies (leader frame, N and N·m)."""
        st = self.state
        if self.config.leader.emergent:
            return st.leader_intent.copy()
        return wrench_at(st.plan, np.minimum(st.step, self.config.max_steps) * self.dt)

    def _leader_perception(self) -> np.ndarray:
        """(n, 6) what a leader reacts to now: handle x, y (m), its velocity x, y (m/s),
        payload yaw (rad) and yaw rate (rad/s), world frame."""
        handle = self._site_xpos[:, self._site["payload/partner"], :2]
        velocity = self._sensordata[:, self._sensor["payload/partner_linvel"]][:, :2]
        quat = self._qpos[:, self._payload_q + 3:self._payload_q + 7]
        yaw_rate = _world_yaw_rate(self._xmat[:, self._payload_body].reshape(-1, 3, 3),
                                   self._qvel[:, self._payload_qd + 3:self._payload_qd + 6])
        return np.concatenate([handle, velocity, yaw_of(quat)[:, None], yaw_rate[:, None]], 1)

    def _update_leader(self, ids: np.ndarray) -> None:
        """The emergent leader's wrench for the next step of environments ``ids``, as intent
        (leader frame, tau_z about the grasp centroid), and its reference."""
        st, cfg = self.state, self.config
        plan = LeaderPlan(**{name: getattr(st.leader, name)[ids]
                             for name in LeaderPlan.__dataclass_fields__})
        steps = np.minimum(st.step[ids], cfg.max_steps)
        t = steps * self.dt
        local_pos, local_vel, local_heading = reference_at(plan, t)
        start = st.leader_start[ids]
        reference = (start[:, :2] + heading_to_world(local_pos, start[:, 2]),
                     heading_to_world(local_vel, start[:, 2]), start[:, 2] + local_heading)
        seen = st.leader_seen[ids, -1 - plan.delay_steps]  # (k, 6), delayed for human walkers
        now = st.leader_seen[ids, -1]
        applied = leader_wrench(plan, reference, seen[:, 0:2], now[:, 2:4], seen[:, 4],
                                now[:, 5], t, st.leader_noise[ids, steps])
        handle = self._site_xpos[ids, self._site["payload/partner"]]
        centroid = self._site_xpos[ids][:, self._grip_site].mean(axis=1)
        force = np.concatenate([applied[:, :2], np.zeros((len(ids), 1))], axis=1)
        torque = applied[:, 2]
        if cfg.partner.intent_reference == "grasp":  # the same resultant, moment at the grasp
            torque = torque + cross(handle - centroid, force)[:, 2]
        heading = world_to_heading(force, self._leader_yaw()[ids])
        st.leader_intent[ids] = np.concatenate([heading[:, :2], torque[:, None]], axis=1)
        st.leader_reference[ids] = np.concatenate([reference[0], reference[2][:, None]], 1)

    @property
    def snapshot(self) -> TransportState:
        """The public, read-only :class:`~paint_data.sim.state.TransportState` after the last
        step or reset (built once per step, on first read)."""
        if self.state is None:
            raise RuntimeError("call reset() before reading the snapshot")
        if self._snapshot is None:
            self._snapshot = self._build_snapshot()
        return self._snapshot

    def _build_snapshot(self) -> TransportState:
        st, rows = self.state, self.rows
        qpos, qvel = self._qpos, self._qvel
        base_pos, base_quat = (a.copy() for a in self._base_pose_rows())
        yaw = yaw_of(base_quat)
        grip_rot = self._site_xmat[:, self._grip_site].reshape(rows, 3, 3)
        payload_quat = qpos[:, self._payload_q + 3:self._payload_q + 7].copy()
        (ee_pos, ee_vel), (pl_pos, pl_vel) = self._kinematics
        team = lambda a: np.ascontiguousarray(self.per_robot(a))  # noqa: E731 - rows -> (n, R)
        intent = self._next_intent()
        leader_world = np.concatenate([heading_to_world(intent[:, :2], self._leader_yaw()),
                                       intent[:, 2:]], axis=1)
        return TransportState(
            episode_step=st.step.copy(), time_s=st.step * self.dt,
            episode_seed=st.episode_seed.copy(), mass_kg=st.mass_kg.copy(),
            intent=intent, leader_wrench_world=leader_world,
            leader_reference=(st.leader_reference.copy() if st.leader_reference is not None
                              else np.zeros((self.n, 3))),
            base_pos=team(base_pos), base_quat=team(base_quat), base_yaw=team(yaw),
            base_twist=team(self._twist.copy()),
            grip_pos=self._site_xpos[:, self._grip_site].copy(),
            grip_quat=team(rotation_to_quat(grip_rot)),
            grip_vel=self._sensordata[:, self._grip_sensor].copy(),
            grip_offset=team(ee_pos.copy()), grip_rel_vel=team(ee_vel.copy()),
            grip_yaw=team(self._grip_yaw(yaw)),
            grasp_wrench=np.ascontiguousarray(self._grasp_wrench()),
            wrench=team(self._privileged_wrench(intent)),
            hl_frame=team(st.history[:, -1].copy()),
            joint_pos=qpos[:, self._joint_q].copy(), joint_vel=qvel[:, self._joint_qd].copy(),
            payload_offset=team(pl_pos.copy()), payload_rel_vel=team(pl_vel.copy()),
            payload_height_in_base=team(self._payload_height.copy()),
            payload_pos=self._site_xpos[:, self._site["payload/com"]].copy(),
            payload_quat=payload_quat,
            payload_vel=self._sensordata[:, self._sensor["payload/linvel"]].copy(),
            payload_tilt_deg=np.degrees(tilt_of(payload_quat)),
            handle_pos=self._site_xpos[:, self._site["payload/partner"]].copy(),
            partner_wrench=self._xfrc[:, self._payload_body].copy(),
            qpos=qpos.copy(), qvel=qvel.copy(),
            **{f"substep_{name}": value.copy() for name, value in self._substep.items()})

    def critic_slices(self) -> dict[str, slice]:
        """Named column ranges of the ``critic`` observation."""
        return _critic_slices(self.frame_dim * self.config.history)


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

    def __init__(self, env: TransportEnv, robot: int):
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
        return _critic_slices(o)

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


def _critic_slices(o_trans_width: int) -> dict[str, slice]:
    """Named column ranges of a ``critic`` observation whose o_trans is this wide."""
    names = [("o_trans", o_trans_width), ("wrench", 3), ("base_twist", 3), ("ee_pos", 3),
             ("ee_vel", 3), ("ee_acc", 3), ("payload_pos", 3), ("payload_vel", 3),
             ("payload_acc", 3), ("ee_yaw", 1), ("payload_mass", 1), ("payload_height", 1)]
    out, start = {}, 0
    for name, width in names:
        out[name] = slice(start, start + width)
        start += width
    return out


# ---------------------------------------------------------------------- helpers
def _world_yaw_rate(rot: np.ndarray, omega_body: np.ndarray) -> np.ndarray:
    """(k,) yaw rate (rad/s) of bodies with (k, 3, 3) orientations and (k, 3) body-frame
    angular velocities: the world z component of R @ omega."""
    # Contiguous operands: einsum's summation order (its last bits) depends on the layout.
    return np.einsum("nj,nj->n", np.ascontiguousarray(rot[:, 2, :]),
                     np.ascontiguousarray(omega_body))


def env_scene(config: EnvConfig, assets=None) -> Scene:
    """The scene an :class:`EnvConfig` describes: its payload and terrain, ``robots`` robots
    at the payload preset's grasp points."""
    return build_scene(config.payload, config.terrain,
                       grasp_mounts(config.payload, config.robots, config.team_embodiments),
                       assets=assets, grasp_time_constant_s=config.grasp_time_constant_s,
                       embodiment=config.robot_embodiments)


def episode_seed(seed: int, index: int) -> int:
    """The seed of episode ``index`` of a run seeded with ``seed`` (a 63-bit integer)."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1, np.uint64)[0] >> 1)


def _push(history: np.ndarray, frame: np.ndarray) -> None:
    history[:, :-1] = history[:, 1:]
    history[:, -1] = frame


def _rotated_qpos(init_qpos: np.ndarray, yaw: np.ndarray, free_adrs) -> np.ndarray:
    """(n, nq) copies of ``init_qpos`` with every free body rotated by ``yaw`` about world z."""
    qpos = np.tile(init_qpos, (yaw.size, 1))
    c, s = np.cos(yaw), np.sin(yaw)
    turn = np.stack([np.cos(yaw / 2), np.zeros_like(yaw), np.zeros_like(yaw), np.sin(yaw / 2)], 1)
    for adr in free_adrs:
        x, y = init_qpos[adr], init_qpos[adr + 1]
        qpos[:, adr], qpos[:, adr + 1] = c * x - s * y, s * x + c * y
        out = np.empty((yaw.size, 4))
        quat_mul(out, turn, np.broadcast_to(init_qpos[adr + 3:adr + 7], (yaw.size, 4)))
        qpos[:, adr + 3:adr + 7] = out
    return qpos


def _tile_plan(plan: WrenchPlan, n: int) -> WrenchPlan:
    return WrenchPlan(plan.profile, np.repeat(plan.duration_s, n), np.repeat(plan.knots_t, n, 0),
                      np.repeat(plan.targets, n, 0), np.repeat(plan.ramp_s, n),
                      plan.ramp_fraction)


def _assign_plan(plan: WrenchPlan, ids: np.ndarray, new: WrenchPlan) -> None:
    plan.duration_s[ids] = new.duration_s
    plan.knots_t[ids] = new.knots_t
    plan.targets[ids] = new.targets
    plan.ramp_s[ids] = new.ramp_s

