"""The configuration of a teacher training run: the environments it trains in and the plain
rsl_rl training dict (PPO, asymmetric actor-critic MLPs with observation normalisation)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from paint_data.errors import ConfigError
from paint_data.formats.policy_file import LATCH_INPUT, checked_spec
from paint_data.models.run_config import RunConfig
from paint_data.sim.embodiment import check_history_length, get_embodiment
from paint_data.sim.env_config import EnvConfig
from paint_data.sim.leaders import (
    check_stiffness_scale_range,
    emergent_leader_kinds,
    split_evenly,
)
from paint_data.task import CONTROL_DT_S
from paint_data.validation import (
    MAX_COUNT,
    MAX_ENVS,
    MAX_WORKERS,
    check_count,
    check_duration,
    check_mass_range,
    check_number,
)

__all__ = ["TeacherConfig", "rsl_train_cfg", "TEACHER_OWNED_ENV_FIELDS", "KL_SCOPES"]

KL_SCOPES = ("all", "unled", "open")
"""Where ``init_kl_weight``'s anchor acts: every environment, those not led by an emergent
leader, or the robots whose oscillation latch is open."""

ROUGH_AMPLITUDE_M = 0.05  # the rough share's bumps (m)

# Environment fields a teacher run sets from its own fields (env field -> teacher field): its
# ``env`` section may not set them, so a file cannot say one thing and train another.
TEACHER_OWNED_ENV_FIELDS = {
    "payload.mass_kg": "mass_range_kg", "num_envs": "envs", "history": "history",
    "episode_seconds": "episode_seconds",
    "seed": "seed", "mass_range_kg": "mass_range_kg", "nthread": "threads",
    "embodiment": "embodiment", "terrain.kind": "rough_share",
    "terrain.rough_amplitude_m": "rough_share",
    "profile.force_max_n": "intent_force_max_n", "profile.torque_max_nm": "intent_torque_max_nm",
    "profile.saturation_probability": "intent_saturation_probability",
    "rewards.force_tracking": "force_tracking_weight",
    "rewards.torque_tracking": "torque_tracking_weight",
    "rewards.sigma_force": "force_tracking_sigma", "rewards.sigma_torque": "torque_tracking_sigma",
    "rewards.termination": "termination_penalty", "rewards.arm_posture": "arm_posture_weight",
    "rewards.payload_height": "payload_height_weight",
    "rewards.payload_tilt": "payload_tilt_weight", "rewards.tilt_free_deg": "tilt_free_deg",
}


def _check_env_base(env: EnvConfig) -> None:
    """ConfigError naming the first field of a teacher's ``env`` section that the teacher sets
    itself (:data:`TEACHER_OWNED_ENV_FIELDS`), unless it holds the default."""
    default = EnvConfig()
    for name in ("robots", "team_embodiments"):
        if getattr(env, name) != getattr(default, name):
            raise ConfigError(f"env.{name}: a teacher trains one robot (teams run its weights "
                              "zero-shot); leave it out of the teacher config")
    for path, owner in TEACHER_OWNED_ENV_FIELDS.items():
        value, expected = env, default
        for name in path.split("."):
            value, expected = getattr(value, name), getattr(expected, name)
        if value != expected:
            raise ConfigError(f"env.{path} is set by the teacher config's own field "
                              f"{owner!r}; set {owner} instead of env.{path}")


@dataclass(kw_only=True)
class TeacherConfig(RunConfig):
    """A teacher training run.

    Attributes:
        out: run directory (TensorBoard logs, checkpoints, ``teacher.onnx``, curves).
        iterations: PPO iterations (each ``steps_per_env`` steps of every environment).
        envs: environments in total.
        rough_share: share of the environments on rough terrain (5 cm).
        partner_share: share of the environments (flat ground) led by emergent leaders
            instead of the scripted profile, split evenly over ``partner_kinds``; 0 (the
            default): every environment has the scripted partner, as every shipped teacher.
        partner_kinds: the emergent leaders of the partner share (:data:`LEADERS`).
        partner_stiffness_scale_range: (low, high) factor on the leaders' impedance, drawn
            log-uniformly per episode: at (1, 16) the impedance leader spans 30-1,440 N/m, from
            its own range to what a teammate is through a stiff grasp (docs/partners.md).
        history: H of the o_trans observation.
        episode_seconds: episode length (s).
        mass_range_kg: (low, high) payload mass drawn uniformly per training episode (kg).
        intent_force_max_n: each training intent force axis is drawn from
            U[-intent_force_max_n, intent_force_max_n] (N); evaluation draws from 40 N.
        intent_torque_max_nm: the training intent yaw torque range likewise (N·m; evaluation
            10 N·m). Widening both trains the evaluation's corner intents as interior ones.
        intent_saturation_probability: share of training intents drawn saturating (every
            axis in the outer 30 % of its range, :class:`ProfileConfig`
            ``saturation_probability``): a curriculum on the full sideways pushes with yaw
            that a uniform draw seldom gives. 0: uniform, as evaluation draws.
        seed: seed of the environments and of torch.
        resume: continue from the newest checkpoint in ``out``.
        bc_steps: admittance steps per environment for the behaviour-cloning warm start
            (0 skips the warm start).
        init_teacher: a teacher policy file (same embodiment and H) whose actor — observation
            normaliser (then frozen), MLP and action std — starts this run exactly, in place of
            the behaviour-cloning warm start: to continue a trained teacher under another
            reward (e.g. the first teacher with the payload-tilt term).
        init_default_arm_joints: with ``init_teacher``: arm joints (0-5: shoulder yaw and
            pitch, elbow pitch and roll, wrist pitch and roll) whose targets the start puts at
            the default pose (the actor's last-layer rows for them zeroed). E.g. (3, 4, 5)
            takes the first teacher's saturated elbow-roll and wrist targets back to the
            level default: 4-5 degrees of payload tilt instead of 16-18.
        init_kl_weight: with ``init_teacher``: lambda of the KL from the PPO actor to the run's
            start (after ``init_default_arm_joints``; written as ``start.onnx``) added to
            PPO's loss on every minibatch, so PPO changes the start only where the reward
            pays for it (:class:`paint_data.models.policy_kl.TeacherKLLoss`). 0: no anchor.
        init_kl_anchor: the policy file that term anchors to, in place of the run's start:
            e.g. a team teacher continued beside the shipped teacher's Table II behaviour.
            None (the default): the start.
        init_kl_scope: where the term acts: ``all`` environments (the default), or
            ``unled`` only, those with ``env``'s own partner (flat and rough), so the led
            environments of ``partner_share`` learn freely while the rest stay near the
            anchor; or ``open`` only, the robots whose oscillation latch is open
            (``env.latch_probability``: the latched ones learn freely while the open ones
            stay near the anchor, docs/teams.md, "An eleventh probe"). The per-sample lambda
            is the same in each.
        critic_warmup_iterations: first iterations in which only the critic trains (the actor
            frozen), so a fresh critic does not pull a trained actor off its policy; the
            learning rate is reset to ``learning_rate`` after them. None: 100 for a run
            started from ``init_teacher``, else 0.
        bc_epochs: epochs of the warm start.
        steps_per_env: rollout length per iteration.
        learning_rate: PPO learning rate (adaptive schedule on the KL).
        init_std: initial action standard deviation (normalised units).
        entropy_coef: PPO entropy bonus.
        save_interval: iterations between checkpoints.
        force_tracking_weight: training weight of the force-tracking term (Table I: 2e-2).
        torque_tracking_weight: training weight of the torque-tracking term (Table I: 1e-2).
        force_tracking_sigma: sigma_force of the force-tracking kernel ((m/s)^2; the paper:
            0.25). Narrower pays more for the last centimetres per second: at 0.25 a
            0.08 m/s error still earns 97 % of the term, and its gradient there is 4.5x smaller
            than at 0.05.
        torque_tracking_sigma: sigma_torque of the torque-tracking kernel ((rad/s)^2; the
            paper: 0.25).
        termination_penalty: training penalty per termination (Table I: 50).
        arm_posture_weight: training weight of the arm posture penalty (Table I: -3e-3).
        payload_height_weight: training weight of the payload height penalty (Table I: -3e-3).
        payload_tilt_weight: training weight of the payload tilt penalty, per rad of tilt
            from level beyond ``tilt_free_deg`` (not in Table I; see below).
        tilt_free_deg: payload tilt the tilt penalty leaves free (deg).
        privileged: the actor reads the true wrench (the teacher). False trains the paper's
            Pure RL baseline instead: the same PPO on o_trans alone, no wrench, no teacher, no
            behaviour-cloning warm start; it is exported as a proprioceptive ``student`` kind
            policy file ``pure_rl.onnx``.
        estimator: an intent estimator file: the paper's Force-Estimator baseline, PPO whose
            actor reads o_trans and this estimator's output instead of the true wrench (no
            teacher, no KL); exported with the estimator inside as a ``student`` kind file
            ``force_estimator.onnx``.
        estimator_online: with ``estimator``: train the estimator inside the PPO loop on the
            policy's own rollouts, supervised on the true wrench, as the Force-Estimator
            baseline's sources do (:class:`paint_data.models.online_estimator.OnlineEstimator`;
            ``estimator`` only initialises it). The trained estimator is written beside the
            policy as ``estimator_online.onnx`` (and embedded in it). False keeps it frozen.
        consolidation_steps: with ``estimator_online``: environment steps the final policy
            runs after PPO (mean actions), its windows filling a fresh buffer of the
            estimator (steps x envs windows: 4 episodes of every environment by default).
        consolidation_updates: then Adam steps of the estimator on that buffer, the step size
            decaying to 0 (:meth:`OnlineEstimator.consolidate`); 0 (the default) skips the
            consolidation. Measured on the Table II Force Est.-4 run (16 episodes per mass):
            its online force error 2.8 / 2.9 / 4.0 N at 2 / 4 / 8 kg became 3.9 / 4.3 / 5.0 N
            after 4,000 steps and 4,000 updates (flat windows), 3.3 / 3.0 / 3.0 N after 1,024
            steps of every batch and 2,000 updates: no reliable gain, so it is off.
        embodiment: the robot trained: ``arm`` or ``legs`` (the payload on a base mount, arm
            stowed, o_trans from the leg joints, base commands only). For ``legs`` the arm
            posture term has nothing to act on (the arm is held stowed) and the joint terms
            are the stowed arm's, constant to the HL: they stay in the sum, carrying no signal.
        threads: CPU threads of the physics batch, the LL and torch (rollouts and PPO
            updates); the run is bit-identical at any count (``paint_data.threads``). The
            command line's default is every CPU available to the process.
        env: the base of every training environment (payload, partner and leader models,
            noise, grasp compliance, envelope, thresholds, the other reward weights, ...).
            The fields the teacher sets from its own fields
            (:data:`TEACHER_OWNED_ENV_FIELDS`: H, episode length, seed, mass range, intent
            limits, tracking and shaping weights, terrain of the rough share) are refused
            here unless left at their defaults, naming the field to set instead, and so are
            ``robots`` and ``team_embodiments``: a teacher trains one robot.

    Why the training weights differ from Table I: with the printed weights a fall costs -50
    while perfect force tracking earns 4e-4 per step, so PPO's advantages are all about not
    falling and tracking drifts (measured: the force-tracking term fell from 3.6e-4 to 3.0e-4
    per step over 1,500 iterations). Training on 1.0 / 0.5 / 5 keeps the same terms and
    signs with tracking as the main signal; evaluation always reports the paper's metrics.
    Posture and payload height keep their Table I weights by default. Measured trade-off: the
    first teacher (these defaults, v1) tilts the payload by 16-18 degrees; weighting posture
    -0.5 and payload height -20 brought the tilt to 3-4 degrees but raised the 8 kg fall rate
    to 0.12-0.19 (runs of 3,000 iterations, 16 evaluation episodes per mass).

    The payload-tilt term (not in Table I; weight per rad of tilt) holds the payload level
    without constraining the arm's posture. Measured (64 episodes per mass on the Table II
    seeds, 2 / 4 / 8 kg; the first teacher, v1: linear 0.067 / 0.068 / 0.074 m/s, angular
    0.092 / 0.092 / 0.099 rad/s, tilt 16-18 degrees, no falls):

    =====================  ======  =====================  =====================  =========
    tilt weight, free band  iters   linear (m/s)           angular (rad/s)        tilt, falls
    =====================  ======  =====================  =====================  =========
    -0.3 / rad, 0           3,000   0.107 / 0.103 / 0.099  0.181 / 0.177 / 0.180  5-5.5 deg, 8-11 %
    -1 / rad, 0             3,000   0.086 / 0.088 / 0.095  0.136 / 0.140 / 0.153  2-3 deg, 0
    -3 / rad, 0             3,000   0.104 / 0.103 / 0.099  0.126 / 0.128 / 0.128  1.5 deg, 0-3 %
    -3 / rad, 3.5 deg       2,500   0.104 / 0.104 / 0.111  0.161 / 0.164 / 0.166  1.9 deg, 2-5 %
    same, torque weight 1   2,500   0.169 / 0.159 / 0.149  0.106 / 0.108 / 0.130  2-3 deg, 0-2 %
    shipped, joints 3-5 a)  0       0.099 / 0.101 / 0.108  0.160 / 0.162 / 0.173  4-5 deg, 1.6 %
    a), then -1 / rad b)    500     0.165 / 0.164 / 0.164  0.235 / 0.221 / 0.200  6-7 deg, 3.1 %
    a), KL 0.1, tq 1 c)     1,500   0.089 / 0.093 / 0.100  0.138 / 0.139 / 0.148  4-5 deg, 1.6 %
    a), KL 0.03, tq 1 c)    1,500   0.106 / 0.106 / 0.111  0.124 / 0.124 / 0.134  4-5 deg, 1.6 %
    KL 0.1 c), 0.03 d)      +2,000  0.084 / 0.086 / 0.096  0.102 / 0.098 / 0.105  3.5-4 deg, 1.6 %
    then KL 0 d)            +1,000  0.080 / 0.082 / 0.089  0.099 / 0.093 / 0.091  2-2.5 deg, 1.6 %
    then force weight 2 d)  +1,000  0.078 / 0.080 / 0.085  0.085 / 0.084 / 0.089  2-3 deg, 0
    same, +800 d)           +800    0.065 / 0.068 / 0.079  0.069 / 0.067 / 0.077  2-2.6 deg, 0-1.6 %
    then 2-12 kg e)         +600    0.069 / 0.069 / 0.075  0.068 / 0.066 / 0.073  2-3 deg, 0-1.6 %
    then 1/2 saturating e)  +600    0.078 / 0.078 / 0.079  0.082 / 0.080 / 0.084  4-4.5 deg, 0
    then 1/4 saturating e)  +200    0.069 / 0.070 / 0.074  0.090 / 0.089 / 0.094  5.2-5.3 deg, 0
    then tilt -2 / rad e)   +400    0.078 / 0.078 / 0.080  0.076 / 0.073 / 0.078  3.6-3.7 deg, 0
    then sigma_f 0.05 f)    +800    0.068 / 0.065 / 0.065  0.183 / 0.187 / 0.195  4.6-4.7 deg, 0
    then both 0.05, -3 f)   +600    0.070 / 0.068 / 0.069  0.100 / 0.101 / 0.109  4.7-5.4 deg, 0
    then -10 beyond 4 f)    +400    0.072 / 0.069 / 0.070  0.094 / 0.095 / 0.100  2.6-3.1 deg, 0
    =====================  ======  =====================  =====================  =========

    a) ``init_teacher`` the first teacher with ``init_default_arm_joints`` (3, 4, 5): its
    saturated elbow-roll and wrist targets at the default pose. b) step size 3e-5, after 100
    critic-only iterations. c) tilt -1 / rad, ``init_kl_weight`` 0.1 or 0.03 (anchored to the
    start), step size 1e-4, torque-tracking weight 1 (docs/teacher.md, "Carrying level": lambda
    0.3 keeps the start as it is). Continuing the first teacher itself under the tilt term does
    not level it (3e-4: its tracking is lost in the first updates; 1e-5: the tilt term does not
    move in 600 iterations). d) the anchor annealed: each row resumes the one above (``resume``)
    with ``init_kl_weight`` lowered, the last with ``force_tracking_weight`` 2.

    e) the curriculum stages, all from checkpoint 6,300 of the row above them and each
    resuming the one above (``mass_range_kg`` (2, 12), then ``intent_saturation_probability``
    0.5, then 0.25 to checkpoint 7,700, then ``payload_tilt_weight`` -2: the second shipped
    teacher, ``artifacts/teacher/v2/``). f) the tracking kernels narrowed, each row resuming
    the one above: ``force_tracking_sigma`` 0.05 (the paper's 0.25 pays 97 % of the term at
    a 0.08 m/s error), then ``torque_tracking_sigma`` 0.05 too with tilt -3 / rad, then tilt
    -10 / rad beyond ``tilt_free_deg`` 4 with ``torque_tracking_weight`` 1.5; the last row is
    the teacher shipped in ``artifacts/teacher/`` (the first, tilting teacher in
    ``artifacts/teacher/v1/``). ``pipelines/level_teacher.py`` runs the whole chain.

    The annealed run (d) meets the first teacher's tracking, 800 iterations after the force
    weight is doubled, at 2-2.6 degrees of tilt, but falls once in 64 episodes at 8 kg (a 38 N
    sideways push with yaw for the whole episode spins it). Saturating intents (every axis in
    the outer 30 % of its range; a uniform draw gives 2.7 % of them) remove that fall; under
    them the tilt creeps back to 5-8 degrees and every way tried to push it under 5 degrees
    again costs linear tracking at the paper's kernel width (tilt -2 or -3 / rad, -3 or -10 /
    rad beyond 4 degrees: 0.077-0.085 m/s; v2, the tilt -2 row: 1.09-1.17x the first
    teacher's). Narrowing the kernels (f) buys it back: the shipped teacher tracks linear
    velocity at 0.95-1.07x the first teacher's and angular at 1.01-1.03x, at 2.6-3.1 degrees
    and no falls. A free band does not buy the tracking
    back either from a level start: with the penalty off below 3.5 degrees the policy still
    holds 1.9 degrees, the level posture the behaviour-cloning warm start (admittance, 2
    degrees) begins in. The default weight stays 0: the level teacher is a chain of stages
    from the first teacher, not one reward.
    """

    iterations: int = 1000
    envs: int = 64
    rough_share: float = 0.25
    partner_share: float = 0.0
    partner_kinds: tuple[str, ...] = ("impedance-leader", "human-walker", "robot-leader")
    partner_stiffness_scale_range: tuple[float, float] = (1.0, 16.0)
    history: int = 8
    episode_seconds: float = 20.0
    mass_range_kg: tuple[float, float] = (0.0, 10.0)
    intent_force_max_n: float = 40.0
    intent_torque_max_nm: float = 10.0
    intent_saturation_probability: float = 0.0
    resume: bool = False
    bc_steps: int = 200
    bc_epochs: int = 40
    init_teacher: str | None = None
    init_default_arm_joints: tuple[int, ...] = ()
    init_kl_weight: float = 0.0
    init_kl_anchor: str | None = None
    init_kl_scope: str = "all"
    critic_warmup_iterations: int | None = None
    steps_per_env: int = 24
    learning_rate: float = 3e-4
    init_std: float = 0.15
    entropy_coef: float = 0.0
    save_interval: int = 100
    force_tracking_weight: float = 1.0
    torque_tracking_weight: float = 0.5
    force_tracking_sigma: float = 0.25
    torque_tracking_sigma: float = 0.25
    termination_penalty: float = 5.0
    arm_posture_weight: float = -3.0e-3
    payload_height_weight: float = -3.0e-3
    payload_tilt_weight: float = 0.0
    tilt_free_deg: float = 0.0
    privileged: bool = True
    estimator: str | None = None
    estimator_online: bool = False
    consolidation_steps: int = 4000
    consolidation_updates: int = 0
    embodiment: str = "arm"
    threads: int = 1
    env: EnvConfig = field(default_factory=EnvConfig)

    @property
    def policy_file(self) -> str:
        """Name of the exported policy file in ``out``."""
        if self.estimator:
            return "force_estimator.onnx"
        return "teacher.onnx" if self.privileged else "pure_rl.onnx"

    @property
    def warmup_iterations(self) -> int:
        """Critic-only iterations at the start (``critic_warmup_iterations`` resolved)."""
        if self.critic_warmup_iterations is not None:
            return self.critic_warmup_iterations
        return 100 if self.init_teacher else 0

    @property
    def actor_groups(self) -> list[str]:
        """Observation groups the actor reads (rsl_rl ``obs_groups``)."""
        if self.estimator:
            return ["policy", "estimated_wrench"]
        if not self.privileged:
            return ["policy"]
        return ["policy", "wrench"] + ([LATCH_INPUT] if self.env.latch_probability else [])

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_env_base(self.env)
        check_count(self.iterations, "--iterations")
        get_embodiment(self.embodiment)
        check_count(self.envs, "--envs", 1, MAX_ENVS)
        check_number(self.rough_share, "rough_share", 0.0, 1.0)
        check_number(self.partner_share, "partner_share", 0.0, 1.0)
        if self.rough_share + self.partner_share > 1.0:
            raise ConfigError(f"rough_share + partner_share must be at most 1, got "
                              f"{self.rough_share:g} + {self.partner_share:g}")
        self.partner_kinds = emergent_leader_kinds(self.partner_kinds, "partner_kinds")
        self.partner_stiffness_scale_range = check_stiffness_scale_range(
            self.partner_stiffness_scale_range)
        check_history_length(self.history, "--history")
        check_duration(self.episode_seconds, "episode_seconds")
        self.mass_range_kg = check_mass_range(self.mass_range_kg, "mass_range_kg")
        check_number(self.intent_force_max_n, "intent_force_max_n", 0.0)
        check_number(self.intent_torque_max_nm, "intent_torque_max_nm", 0.0)
        check_number(self.intent_saturation_probability, "intent_saturation_probability",
                     0.0, 1.0)
        if self.estimator_online and not self.estimator:
            raise ConfigError("--estimator-online trains an estimator inside PPO and needs the "
                              "file that starts it: pass --estimator PATH")
        check_count(self.threads, "--threads", 1, MAX_WORKERS)
        check_count(self.consolidation_steps, "consolidation_steps", 1, MAX_COUNT)
        check_count(self.consolidation_updates, "consolidation_updates", 0, MAX_COUNT)
        if self.critic_warmup_iterations is not None:
            check_count(self.critic_warmup_iterations, "critic_warmup_iterations", 0,
                        MAX_COUNT)
        self.init_default_arm_joints = tuple(self.init_default_arm_joints)
        if any(j not in range(6) for j in self.init_default_arm_joints):
            raise ConfigError("init_default_arm_joints must be arm joints 0-5, got "
                              f"{list(self.init_default_arm_joints)}")
        if self.init_default_arm_joints and self.embodiment != "arm":
            raise ConfigError("init_default_arm_joints sets arm targets: the "
                              f"{self.embodiment} embodiment has none")
        check_number(self.init_kl_weight, "init_kl_weight", 0.0)
        if self.init_kl_scope not in KL_SCOPES:
            raise ConfigError(f"init_kl_scope must be one of {', '.join(KL_SCOPES)}, got "
                              f"{self.init_kl_scope!r}")
        if (self.init_kl_anchor or self.init_kl_scope != "all") and not self.init_kl_weight:
            raise ConfigError("init_kl_anchor and init_kl_scope shape the KL anchor: set "
                              "init_kl_weight > 0")
        if self.init_kl_scope == "open" and not self.env.latch_probability:
            raise ConfigError("init_kl_scope open anchors the robots whose latch is open: set "
                              "env.latch_probability (and env.oscillation_lowpass_s)")
        if self.init_kl_anchor is not None:
            checked_spec(self.init_kl_anchor, "teacher")
        for name in ("force_tracking_sigma", "torque_tracking_sigma"):
            check_number(getattr(self, name), name, 0.0, above=True)
        for name in ("init_default_arm_joints", "init_kl_weight"):
            if getattr(self, name) and not self.init_teacher:
                raise ConfigError(f"{name} acts on the start of --init-teacher: "
                                  "pass --init-teacher PATH")
        if self.init_teacher and not (self.privileged and not self.estimator):
            raise ConfigError("--init-teacher starts a privileged teacher run: it reads the "
                              "true wrench, so it cannot start --pure-rl or --estimator runs")

    def env_configs(self) -> list[EnvConfig]:
        """The run's environments: the flat ones, then the rough ones (seed + 1), then one flat
        batch per emergent leader of the partner share (seed + 2, + 3, ...); payloads of
        ``mass_range_kg``, intents within the ``intent_*_max`` limits and the training
        reward weights. The termination penalty is per termination,
        so it is divided by the control period (reward weights are per second, times dt)."""
        flat, rough, shares = self._batch_sizes()
        rewards = replace(self.env.rewards, force_tracking=self.force_tracking_weight,
                          torque_tracking=self.torque_tracking_weight,
                          sigma_force=self.force_tracking_sigma,
                          sigma_torque=self.torque_tracking_sigma,
                          termination=-self.termination_penalty / CONTROL_DT_S,
                          arm_posture=self.arm_posture_weight,
                          payload_height=self.payload_height_weight,
                          payload_tilt=self.payload_tilt_weight,
                          tilt_free_deg=self.tilt_free_deg)
        profile = replace(self.env.profile, force_max_n=self.intent_force_max_n,
                          torque_max_nm=self.intent_torque_max_nm,
                          saturation_probability=self.intent_saturation_probability)
        base = replace(self.env, history=self.history, episode_seconds=self.episode_seconds,
                       seed=self.seed, mass_range_kg=self.mass_range_kg, rewards=rewards,
                       profile=profile, nthread=self.threads, embodiment=self.embodiment)
        configs = []
        if flat:
            configs.append(replace(base, num_envs=flat))
        if rough:
            terrain = replace(base.terrain, kind="rough", rough_amplitude_m=ROUGH_AMPLITUDE_M)
            configs.append(replace(base, num_envs=rough, seed=self.seed + 1, terrain=terrain))
        for k, (kind, count) in enumerate(zip(self.partner_kinds, shares)):
            if count:
                leader = replace(base.leader, kind=kind,
                                 stiffness_scale_range=self.partner_stiffness_scale_range)
                configs.append(replace(base, num_envs=count, seed=self.seed + 2 + k,
                                       leader=leader))
        return configs

    def _batch_sizes(self) -> tuple[int, int, list[int]]:
        """Environments on flat ground with ``env``'s partner, on rough ground, and led by
        each of ``partner_kinds`` (the batches of :meth:`env_configs`, empty ones dropped)."""
        rough = int(round(self.envs * self.rough_share))
        led = int(round(self.envs * self.partner_share))
        return self.envs - rough - led, rough, split_evenly(led, len(self.partner_kinds))

    def kl_anchored_batches(self) -> set[int] | None:
        """Indices into :meth:`env_configs` of the batches the KL anchor acts on (None:
        every batch, ``init_kl_scope`` ``all``): the unled ones, which come first."""
        if self.init_kl_scope in ("all", "open"):  # open: masked by wrench_latched instead
            return None
        flat, rough, _ = self._batch_sizes()
        return set(range(bool(flat) + bool(rough)))


def rsl_train_cfg(config: TeacherConfig) -> dict:
    """The plain rsl_rl 5.x training dict for ``config``."""
    mlp = {"hidden_dims": [128, 128, 128], "activation": "elu", "obs_normalization": True}
    return {
        "num_steps_per_env": config.steps_per_env,
        "save_interval": config.save_interval,
        "obs_groups": {"actor": config.actor_groups, "critic": ["critic"]},
        "logger": "tensorboard",
        "multi_gpu": None,
        "check_for_nan": True,
        "algorithm": {"class_name": "PPO", "num_learning_epochs": 5, "num_mini_batches": 4,
                      "clip_param": 0.2, "gamma": 0.99, "lam": 0.95, "value_loss_coef": 1.0,
                      "entropy_coef": config.entropy_coef,
                      "learning_rate": config.learning_rate, "max_grad_norm": 1.0,
                      "schedule": "adaptive", "desired_kl": 0.01},
        "actor": {"class_name": "MLPModel", **mlp, "distribution_cfg": {
            "class_name": "GaussianDistribution", "init_std": config.init_std,
            "std_type": "log"}},
        "critic": {"class_name": "MLPModel", **mlp},
    }
