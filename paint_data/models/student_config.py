"""The configuration of a student distillation run (offline, then DAgger rounds)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from paint_data.errors import ConfigError
from paint_data.formats.estimator_file import checked_estimator_spec
from paint_data.formats.policy_file import checked_spec
from paint_data.models.estimator_data import check_target
from paint_data.models.run_config import RunConfig
from paint_data.sim.embodiment import check_history_length
from paint_data.sim.env_config import EnvConfig
from paint_data.sim.leaders import (
    check_stiffness_scale_range,
    emergent_leader_kinds,
    split_evenly,
)
from paint_data.task import EVAL_MASSES_KG
from paint_data.validation import (
    MAX_ENVS,
    MAX_WORKERS,
    check_count,
    check_dataset_dir,
    check_mass,
    check_number,
)

__all__ = ["StudentConfig", "OBJECTIVES", "ACTOR_INITS"]

OBJECTIVES = ("kl", "mse")
"""``kl``: closed-form KL to the teacher's Gaussian (PAINT); ``mse``: squared error of the
means (the BC-distillation baseline)."""
ACTOR_INITS = ("fresh", "teacher")


@dataclass(kw_only=True)
class StudentConfig(RunConfig):
    """One student training run (offline distillation, then optional DAgger rounds).

    Attributes:
        dataset: dataset(s) with teacher labels (teacher acting or ``--label-teacher``).
        out: run directory.
        history: H of o_trans the student reads (the environment's ``--history``).
        objective: ``kl`` (PAINT) or ``mse`` (BC distillation of the teacher's mean).
        use_estimator: give the actor beta_est (False for the BC baseline).
        estimator: a frozen estimator file, or None to train one jointly (Eq. 8).
        estimator_history: H of the jointly trained estimator (None: ``history``).
        estimator_weight: weight of Eq. 8 (N², (N·m)²) beside the KL when trained jointly.
        estimator_target: what the jointly trained estimator learns
            (``estimator_data.TARGETS``): ``intent``, the dataset's privileged wrench (every
            shipped student), or ``received``, the wrench through the robot's own grasp, which
            a team robot's wrench is (docs/teams.md, "A sixth probe").
        estimate_lowpass_s: time constant (s) of a low-pass between the estimator and the
            actor (:mod:`paint_data.lowpass`), state the student carries between steps: a
            *filtered* student. Pair it with ``env.wrench_lowpass_s`` of the same value, the
            filter the teacher's labels were made through, so the actor learns the teacher's
            answer to the filtered wrench from its own filtered estimate. 0 (the default): no
            filter, as every shipped student (docs/teams.md, "An eighth probe").
        actor_init: where the actor starts: ``fresh`` (random weights; every shipped student)
            or ``teacher``, an exact copy of ``teacher``'s actor with beta_est in place of the
            wrench (:func:`~paint_data.models.actor_init.student_actor_from_policy_file`;
            needs ``teacher`` with the student's H and embodiment). Where the data leaves a
            direction of the actor's inputs free, it keeps the teacher's answer there.
        freeze_actor: keep the actor as ``actor_init`` made it and train only the jointly
            trained estimator (Eq. 8), on the frames the student's own DAgger rounds visit.
        teacher: the teacher policy file that labels DAgger rounds (needed when
            ``dagger_rounds`` > 0).
        epochs: most epochs of the offline phase.
        round_epochs: most epochs after each DAgger round.
        batch_size: frames per gradient step.
        learning_rate: Adam step size.
        patience: epochs without a better validation loss before stopping.
        dagger_rounds: DAgger rounds after the offline phase.
        dagger_episodes: episodes collected per round.
        dagger_partner_share: share of each round's episodes collected with emergent leaders
            at the handle instead of ``env``'s partner, split evenly over
            ``dagger_partner_kinds`` (each led collection: ``env`` with its leader's kind
            replaced), so the student learns the teacher's answer to partners that react to
            its motion. 0 (the default): every round in ``env``, as every shipped student.
        dagger_partner_kinds: the emergent leaders of that share (``sim.leaders.LEADERS``).
        dagger_partner_stiffness_scale_range: (low, high) factor on the leaders' impedance,
            drawn log-uniformly per episode, as ``TeacherConfig.partner_stiffness_scale_range``.
        dagger_partner_teacher: the teacher policy file that labels the led collections of
            ``dagger_partner_share`` (None: ``teacher`` labels them too). A second privileged
            expert: the pair acts as one teacher that sees which partner holds the handle, a
            privileged input the student must infer from its own histories.
        workers: collection worker processes.
        eval_episodes: closed-loop evaluation episodes per mass after each phase (0: none).
        eval_masses: masses (kg) of those evaluations.
        seed: split, training, collection and evaluation seed.
        threads: CPU threads: torch's, the physics / LL threads of closed-loop evaluations,
            and of DAgger collection shared out over ``workers`` (None: torch's default and
            one physics thread). Results are the same at any count.
        env: the environment DAgger rounds and evaluations run in (its ``history`` is raised
            to the student's H if shorter).
    """

    dataset: str | list[str]
    out: str = "runs/student"
    history: int = 8
    objective: str = "kl"
    use_estimator: bool = True
    estimator: str | None = None
    estimator_history: int | None = None
    estimator_weight: float = 0.01
    estimator_target: str = "intent"
    estimate_lowpass_s: float = 0.0
    actor_init: str = "fresh"
    freeze_actor: bool = False
    teacher: str | None = None
    epochs: int = 40
    round_epochs: int = 15
    batch_size: int = 1024
    learning_rate: float = 1e-3
    patience: int = 6
    dagger_rounds: int = 0
    dagger_episodes: int = 128
    dagger_partner_share: float = 0.0
    dagger_partner_kinds: tuple[str, ...] = ("impedance-leader", "human-walker", "robot-leader")
    dagger_partner_stiffness_scale_range: tuple[float, float] = (1.0, 16.0)
    dagger_partner_teacher: str | None = None
    workers: int = 2
    eval_episodes: int = 8
    eval_masses: tuple[float, ...] = EVAL_MASSES_KG
    threads: int | None = None
    env: EnvConfig = field(default_factory=EnvConfig)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.objective not in OBJECTIVES:
            raise ConfigError(f"unknown objective {self.objective!r}; choose kl or mse")
        check_target(self.estimator_target, "estimator_target")
        check_number(self.estimate_lowpass_s, "estimate_lowpass_s", 0.0, 10.0)
        if self.estimate_lowpass_s and not self.use_estimator:
            raise ConfigError("estimate_lowpass_s filters the estimate, and this student uses "
                              "no estimator (use_estimator: false); set it to 0")
        if self.estimate_lowpass_s and self.env.wrench_lowpass_order != 1:
            raise ConfigError("a filtered student's low-pass has one stage; set "
                              "env.wrench_lowpass_order to 1 "
                              f"(got {self.env.wrench_lowpass_order})")
        check_history_length(self.history, "--history")
        for path in self.dataset if isinstance(self.dataset, list | tuple) else [self.dataset]:
            check_dataset_dir(path, "--dataset")
        check_count(self.dagger_rounds, "--dagger-rounds", 0)
        check_count(self.dagger_episodes, "--dagger-episodes")
        check_number(self.dagger_partner_share, "dagger_partner_share", 0.0, 1.0)
        self.dagger_partner_kinds = emergent_leader_kinds(self.dagger_partner_kinds,
                                                          "dagger_partner_kinds")
        self.dagger_partner_stiffness_scale_range = check_stiffness_scale_range(
            self.dagger_partner_stiffness_scale_range)
        check_count(self.epochs, "--epochs")
        check_count(self.round_epochs, "round_epochs")
        check_count(self.eval_episodes, "--eval-episodes", 0, MAX_ENVS)
        check_count(self.workers, "workers", 1, MAX_WORKERS)
        if self.threads is not None:
            check_count(self.threads, "--threads", 1, MAX_WORKERS)
        for mass in self.eval_masses:
            check_mass(mass, "eval_masses")
        if self.actor_init not in ACTOR_INITS:
            raise ConfigError(f"unknown actor_init {self.actor_init!r}; choose fresh or teacher")
        if self.actor_init == "teacher" and (not self.teacher or not self.use_estimator):
            raise ConfigError("actor_init: teacher copies --teacher PATH's actor, which reads "
                              "the wrench: give --teacher and keep the estimator")
        if self.freeze_actor and (self.estimator is not None or not self.use_estimator):
            raise ConfigError("freeze_actor trains only the jointly trained estimator: give "
                              "no --estimator file and keep the estimator")
        if self.dagger_rounds and not self.teacher:
            raise ConfigError("DAgger rounds need --teacher PATH to label the student's data")
        if self.teacher is not None:
            teacher = checked_spec(self.teacher, "teacher")
            if self.actor_init == "teacher" and teacher.history != self.history:
                raise ConfigError(f"actor_init: teacher needs a teacher of the student's H "
                                  f"({self.history}); {self.teacher} reads "
                                  f"{teacher.history} frames")
        if self.dagger_partner_teacher is not None:
            checked_spec(self.dagger_partner_teacher, "teacher")
        if self.estimator is not None:
            if not self.use_estimator:
                raise ConfigError("--estimator given but the student uses no estimator")
            checked_estimator_spec(self.estimator, self.history)

    @property
    def env_config(self) -> EnvConfig:
        """The environment of DAgger rounds and evaluations: it keeps at least the student's
        H frames (policy files read the last H frames they need) and runs on ``threads``."""
        return replace(self.env, history=max(self.history, self.env.history),
                       nthread=self.threads or self.env.nthread)

    def dagger_collections(self) -> list[tuple[str, int, EnvConfig, str | None]]:
        """Each DAgger round's collections as (name, episodes, environment, labelling teacher
        file): ``env``'s own partner first (name ``""``, ``teacher``), then one per leader of
        ``dagger_partner_share`` (named by its kind, ``dagger_partner_teacher`` or
        ``teacher``); the episodes split as the teacher splits its environments, and a
        collection of no episodes left out."""
        led = int(round(self.dagger_episodes * self.dagger_partner_share))
        base = self.env_config
        collections = [("", self.dagger_episodes - led, base, self.teacher)]
        for kind, count in zip(self.dagger_partner_kinds,
                               split_evenly(led, len(self.dagger_partner_kinds))):
            leader = replace(base.leader, kind=kind,
                             stiffness_scale_range=self.dagger_partner_stiffness_scale_range)
            collections.append((kind, count, replace(base, leader=leader),
                                self.dagger_partner_teacher or self.teacher))
        return [c for c in collections if c[1] > 0]
