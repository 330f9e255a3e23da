"""The configuration of a batch of transport episodes (:class:`EnvConfig`) and the scene it
describes; see :mod:`paint_data.sim.env` for the environment itself."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from paint_data.errors import ConfigError
from paint_data.lowpass import WrenchFilter
from paint_data.sim.embodiment import check_history_length, get_embodiment
from paint_data.sim.leaders import LeaderConfig
from paint_data.sim.partner import PartnerConfig
from paint_data.sim.profiles import ProfileConfig
from paint_data.sim.rewards import RewardConfig
from paint_data.sim.scene import (
    MAX_ROBOTS,
    PayloadConfig,
    Scene,
    build_scene,
    check_grasp_time_constant,
    grasp_mounts,
)
from paint_data.sim.terrain import TerrainConfig
from paint_data.task import CONTROL_DT_S
from paint_data.validation import (
    MAX_ENVS,
    MAX_WORKERS,
    check_count,
    check_duration,
    check_mass_range,
    check_number,
    check_seed,
)

__all__ = ["EnvConfig", "NoiseConfig", "TEAM_WRENCHES", "WRENCH_OBSERVATIONS", "env_scene",
           "episode_seed"]

TEAM_WRENCHES = ("received", "leader")
WRENCH_OBSERVATIONS = ("intent", "received")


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
        robots: R, robots on the payload (1-8; 6 and 8 on the beam and table presets), at
            the payload preset's grasp points.
        team_wrench: what a team robot's privileged ``wrench`` shows: ``received`` (the
            wrench through its own grasp, what its estimator must infer) or ``leader`` (an
            oracle: the leader's intent expressed at its own grasp, heading frame: the force
            F and tau_z + ((p_centroid - p_grip) x F)_z). Ignored for one robot.
        grasp_time_constant_s: time constant of the grasp welds (s): 0.02 holds rigidly (as
            every shipped model was trained); 0.1-0.2 is a compliant grasp that lets teams
            absorb the wrenches their robots exert on each other (docs/teams.md).
        team_embodiments: one embodiment name per robot, robot 0 first, for a mixed team
            (e.g. ``("arm", "legs")`` on the ``long`` payload); empty (the default): every
            robot is ``embodiment``. A mixed team sets ``embodiment`` to robot 0's; one that
            names a single embodiment is that homogeneous team.
        critic_payload_tilt: append the payload's tilt from level (rad) to the ``critic``
            observation, the input of the ``payload_tilt`` reward term, which the critic
            cannot otherwise read (docs/teams.md, "A fifth probe"). Off by default: every
            shipped model's critic was trained without it.
        wrench_observation: what one robot's privileged ``wrench`` observation (the
            teacher's and the critic's input) shows: ``intent`` (the partner's push at the
            grasp, as every shipped teacher was trained) or ``received`` (the wrench through
            its own grasp, the payload's dynamics included: what a team robot's ``wrench``
            shows with ``team_wrench: received``; docs/teams.md, "A sixth probe"). The
            recorded wrench, the rewards and the metrics keep the intent. Teams follow
            ``team_wrench``.
        wrench_lowpass_s: time constant (s) of a first-order low-pass through which the
            ``wrench`` observation (intent, or received in teams) reaches the policy, before
            its noise; the critic, the recorded wrench, the rewards and the metrics keep the
            unfiltered wrench. A policy driven by an estimator (``--estimator-mode drive``)
            reads the estimate through the same low-pass. Each episode's filter starts at its
            first wrench. A robot that answers every change of the wrench at once oscillates
            against its teammates through a rigid grasp; the filter trades Table II tracking
            for that stability (docs/teams.md, "A seventh probe"). 0 (the default): no
            filter, as every shipped model was trained.
        wrench_lowpass_order: stages of that low-pass in series (1-4), each of time constant
            ``wrench_lowpass_s``: 1 (the default) the first-order filter; 2 a critically
            damped second-order one, whose slow-signal lag is 2 ``wrench_lowpass_s`` and
            whose attenuation of a fast oscillation is the square of one stage's
            (:mod:`paint_data.lowpass`; docs/teams.md, "A ninth probe").
        wrench_lowpass_range_s: (low, high) time constants (s): each episode draws its
            robots' ``wrench_lowpass_s`` uniformly from them, to train one policy for a range
            of deployment settings; None (the default): every episode uses
            ``wrench_lowpass_s``. Drawn after everything else of an episode's start, so the
            first episodes are otherwise those without it (later ones draw on from the same
            generators). The environment's filter only: a driving
            estimate keeps ``wrench_lowpass_s``.
        oscillation_lowpass_s: the *oscillation latch*: a robot whose ``wrench`` input
            oscillates — the RMS over the last second of its planar force's part faster than
            a 0.1 s low-pass exceeds ``oscillation_threshold_n`` — switches its low-pass to
            this time constant (s) for the rest of its episode (:class:`paint_data.lowpass.
            WrenchFilter`). A robot that answers its wrench quickly oscillates against
            teammates through a rigid payload within a fraction of a second; one led by a
            partner does not, so one policy stays fast alone and slows in a team, telling the
            two apart from its own wrench (docs/teams.md, "A tenth probe"). It applies to
            the environment's filter and to a driving estimate. 0 (the default): no latch.
        oscillation_threshold_n: the RMS (N) that latches ``oscillation_lowpass_s``. The
            default 20 N sits above the one-robot cells of Table II and the partner matrix
            (at most 15 N with the analytic estimate) and below every team's first second.
        latch_probability: each episode's robots start with their latch tripped with this
            probability (0-1), to train one robot for both sides of the latch: a teacher
            trained with it reads ``wrench_latched`` (docs/teams.md, "An eleventh probe").
            Needs ``oscillation_lowpass_s``. Drawn after ``wrench_lowpass_range_s``.
        latched_wrench_observation: what a latched robot's privileged ``wrench`` shows,
            ``intent`` or ``received`` (one robot; see ``wrench_observation``); None (the
            default): ``wrench_observation``.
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
    critic_payload_tilt: bool = False
    wrench_observation: str = "intent"
    wrench_lowpass_s: float = 0.0
    wrench_lowpass_order: int = 1
    wrench_lowpass_range_s: tuple[float, float] | None = None
    oscillation_lowpass_s: float = 0.0
    oscillation_threshold_n: float = 20.0
    latch_probability: float = 0.0
    latched_wrench_observation: str | None = None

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
        if self.wrench_observation not in WRENCH_OBSERVATIONS:
            raise ConfigError(f"unknown wrench_observation {self.wrench_observation!r}; choose "
                              f"{' or '.join(WRENCH_OBSERVATIONS)}")
        self.wrench_lowpass_s = check_number(self.wrench_lowpass_s, "wrench_lowpass_s", 0.0,
                                             10.0, unit="s")
        check_count(self.wrench_lowpass_order, "wrench_lowpass_order", 1, 4)
        if self.wrench_lowpass_range_s is not None:
            self.wrench_lowpass_range_s = check_lowpass_range(self.wrench_lowpass_range_s)
        self.oscillation_lowpass_s = check_number(
            self.oscillation_lowpass_s, "oscillation_lowpass_s", 0.0, 10.0, unit="s")
        self.oscillation_threshold_n = check_number(
            self.oscillation_threshold_n, "oscillation_threshold_n", 0.0, above=True, unit="N")
        self.latch_probability = check_number(self.latch_probability, "latch_probability",
                                              0.0, 1.0)
        if self.latch_probability and not self.oscillation_lowpass_s:
            raise ConfigError(f"latch_probability {self.latch_probability:g} needs the latch: "
                              "set oscillation_lowpass_s (s) too")
        if self.latched_wrench_observation not in (None, *WRENCH_OBSERVATIONS):
            raise ConfigError("unknown latched_wrench_observation "
                              f"{self.latched_wrench_observation!r}; choose "
                              f"{' or '.join(WRENCH_OBSERVATIONS)}")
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
    def filters_wrench(self) -> bool:
        """The policy's ``wrench`` reaches it through a low-pass (or the oscillation latch)."""
        return bool(self.wrench_lowpass_s or self.wrench_lowpass_range_s
                    or self.oscillation_lowpass_s)

    def wrench_filter(self, rows: int) -> WrenchFilter:
        """A :class:`~paint_data.lowpass.WrenchFilter` of ``rows`` robot rows as this config
        sets it: ``wrench_lowpass_s`` (``wrench_lowpass_order`` stages) and the latch."""
        return WrenchFilter(rows, CONTROL_DT_S, self.wrench_lowpass_s, self.wrench_lowpass_order,
                            self.oscillation_lowpass_s, self.oscillation_threshold_n)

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


def check_lowpass_range(value) -> tuple[float, float]:
    """``(low, high)`` time constants (s), or ConfigError unless 0 <= low <= high <= 10."""
    try:
        low, high = (check_number(v, "wrench_lowpass_range_s", 0.0, 10.0, unit="s")
                     for v in value)
    except (TypeError, ValueError):
        low = high = None
    if low is None or low > high:
        raise ConfigError("wrench_lowpass_range_s must be [LOW, HIGH] time constants with "
                          f"0 <= LOW <= HIGH <= 10 s, got {value!r}")
    return low, high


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
