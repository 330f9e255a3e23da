"""The high-level (HL) cooperative-transport environment, vectorised over N simulations.

One process steps N copies of the scene with ``mujoco.batch.Batch`` on ``nthread`` threads
(one by default); the LL locomotion policy runs batched inside, on as many threads. Control is
50 Hz: each :meth:`TransportEnv.step` applies the HL action, runs the LL once and advances
physics by 2 x 10 ms.

Teams (``EnvConfig.robots`` = R, 1-8): one payload, R robots at the preset's grasp points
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

The observation / action layout is the embodiment's contract (:mod:`paint_data.sim.embodiment`),
written down part by part in :mod:`paint_data.sim.observations`; the intent and the emergent
leaders are :mod:`paint_data.sim.intent`, the derived kinematics :mod:`paint_data.sim.kinematics`.

``step`` returns rewards per robot row (rows,) and terminated / truncated per environment
(n,): a team's episode ends when any of its robots falls.

Mixed teams (``EnvConfig.team_embodiments``): robots of different embodiments on one payload,
in a padded row layout; see :mod:`paint_data.sim.team`.

The physical state after each step is published as one read-only
:class:`~paint_data.sim.state.TransportState` (``env.snapshot``); nothing outside ``sim/`` reads
the env's private arrays.

Derived quantities MuJoCo computes inside mj_step (site positions, sensors, grasp forces)
describe the state at the start of the last substep, i.e. they lag ``qpos``/``qvel`` by 10 ms.

Randomness: every episode draws its payload mass, initial heading, wrench plan and all of its
per-step noise at reset from its own generator, so an episode is a function of its seed alone.
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import batch as mj_batch

from paint_data.assets import ensure_assets
from paint_data.errors import ConfigError, SimulationError
from paint_data.sim import spot_constants as spot
from paint_data.sim.embodiment import get_embodiment
from paint_data.sim.env_config import (
    TEAM_WRENCHES,
    EnvConfig,
    NoiseConfig,
    env_scene,
    episode_seed,
)
from paint_data.sim.intent import (
    advance_leaders,
    filter_wrench,
    privileged_wrench,
    reset_leaders,
    start_leaders,
)
from paint_data.sim.kinematics import (
    base_pose_rows,
    base_twist,
    leader_yaw,
    payload_height,
    received_wrench,
    relative_kinematics,
)
from paint_data.sim.locomotion import CommandEnvelope, Locomotion
from paint_data.sim.math3d import tilt_of
from paint_data.sim.observations import (
    build_snapshot,
    critic_slices,
    observation_groups,
    proprio_frame,
    push_frame,
)
from paint_data.sim.partner import partner_xfrc
from paint_data.sim.profiles import assign_plan, sample_plans, tile_plan, wrench_at
from paint_data.sim.rewards import RewardInputs, compute_rewards
from paint_data.sim.scene import PayloadConfig, Scene, rotated_qpos
from paint_data.sim.state import EnvState, TransportState
from paint_data.sim.team import TeamMember, encode_for
from paint_data.task import CONTROL_DT_S

__all__ = ["EnvConfig", "NoiseConfig", "TransportEnv", "TeamMember", "TERMINATION_REASONS",
           "episode_seed", "env_scene", "encode_for", "TEAM_WRENCHES"]

TERMINATION_REASONS = ("none", "fall", "payload_drop", "unstable", "timeout")
BAD_STATE_WARNINGS = [int(mujoco.mjtWarning.mjWARN_BADQPOS), int(mujoco.mjtWarning.mjWARN_BADQVEL),
                      int(mujoco.mjtWarning.mjWARN_BADQACC)]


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
        self._payload_tilt = np.zeros(self.n)
        self._received = np.zeros((self.rows, 3))
        self._snapshot: TransportState | None = None  # built on first read after a change
        self._substep = {name: np.zeros((n,) + getattr(self, f"_{name}")[0].shape) for name in
                         ("qpos", "qvel", "qacc_warmstart", "ctrl", "time")}
        self._substep["payload_xfrc"] = np.zeros((n, 6))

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
            mass_kg=np.zeros(n), plan=tile_plan(plan, n),
            noise=np.zeros((n, self.config.max_steps + 1, self.robots, self._noise_dim)),
            history=np.zeros((rows, h, self.frame_dim)),
            noisy_history=np.zeros((rows, h, self.frame_dim)),
            action=np.zeros((rows, self.action_dim)),
            joint_command=np.zeros((rows, 18)),
            prev_vel=np.zeros((rows, 2, 3)), acc=np.zeros((rows, 2, 3)),
            prev_qvel=np.zeros((rows, 6)), target_z=np.zeros(n),
            wrench_filter=self.config.wrench_filter(rows))
        if self.config.leader.emergent:
            start_leaders(self, n)
        self.reset_envs(np.arange(n))
        return observation_groups(self)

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
        assign_plan(st.plan, ids, plan)
        st.noise[ids] = noise
        st.step[ids] = 0
        self._qpos[ids] = rotated_qpos(self.scene.init_qpos, yaw,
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
        frame, noisy = proprio_frame(self, ids)
        st.history[rows] = frame[:, None, :]  # padded with the first frame, like lerobot
        st.noisy_history[rows] = noisy[:, None, :]
        if cfg.leader.emergent:  # drawn after everything else: scripted episodes unchanged
            reset_leaders(self, ids, rngs)
        if cfg.wrench_lowpass_range_s is not None:  # drawn last as well
            tau = np.array([r.uniform(*cfg.wrench_lowpass_range_s) for r in rngs])
            st.wrench_filter.time_constant_s[rows] = np.repeat(tau, self.robots)
        latched = None
        if cfg.latch_probability:
            latched = np.repeat([r.random() < cfg.latch_probability for r in rngs], self.robots)
        filter_wrench(self, rows, start=True, start_latched=latched)
        self._snapshot = None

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
        robot_wrench = privileged_wrench(self, wrench)  # what each robot's `wrench` showed

        qpos, qvel = self._qpos, self._qvel
        rows = self.rows
        _, base_quat = base_pose_rows(self)
        handle = self._site_xpos[:, self._site["payload/partner"]]
        ground = self.scene.terrain.height_at(handle[:, :2])
        self._xfrc[:, self._payload_body] = partner_xfrc(
            cfg.partner, wrench, leader_yaw(self), handle,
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
        frame, noisy = proprio_frame(self)
        push_frame(st.history, frame)
        push_frame(st.noisy_history, noisy)
        if cfg.leader.emergent:
            advance_leaders(self, active)
        filter_wrench(self, None if active is None else self.robot_rows(ids))

        info = {"reward_terms": terms, "termination_reason": reasons, "fell": fell,
                "wrench": wrench, "base_command": base_cmd, "arm_command": arm_cmd,
                "command": (base_cmd if self.action_dim == 3
                            else np.concatenate([base_cmd, arm_cmd], axis=1)),
                "episode_step": st.step.copy(), "mass_kg": st.mass_kg.copy()}
        self._snapshot = None
        done = np.flatnonzero(terminated | truncated)
        if cfg.auto_reset and done.size:
            self.reset_envs(done)
        return observation_groups(self), reward, terminated, truncated, info

    def _refresh_derived(self) -> None:
        """Recompute the cached twist, kinematics, payload height and received wrench of every
        robot row, and each environment's payload tilt (rad)."""
        self._twist = base_twist(self)
        self._kinematics = relative_kinematics(self)
        self._payload_height = payload_height(self)
        self._payload_tilt = tilt_of(self._qpos[:, self._payload_q + 3:self._payload_q + 7])
        if self.robots > 1 or "received" in (self.config.wrench_observation,
                                              self.config.latched_wrench_observation):
            self._received = received_wrench(self)

    def _evaluate(self, action, prev_action, wrench, unstable):
        cfg, st = self.config, self.state
        qpos, qvel = self._qpos, self._qvel
        base_pos, quat = base_pose_rows(self)
        up_z = 1.0 - 2.0 * (quat[:, 1] ** 2 + quat[:, 2] ** 2)
        ground = self.scene.terrain.height_at(base_pos[:, :2])
        payload_com = self._site_xpos[:, self._site["payload/com"]]
        payload_tilt = self._payload_tilt  # rad, (n,)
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
        return observation_groups(self)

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

    @property
    def snapshot(self) -> TransportState:
        """The public, read-only :class:`~paint_data.sim.state.TransportState` after the last
        step or reset (built once per step, on first read)."""
        if self.state is None:
            raise RuntimeError("call reset() before reading the snapshot")
        if self._snapshot is None:
            self._snapshot = build_snapshot(self)
        return self._snapshot

    def critic_slices(self) -> dict[str, slice]:
        """Named column ranges of the ``critic`` observation."""
        return critic_slices(self.frame_dim * self.config.history,
                             self.config.critic_payload_tilt)
