"""The paper's evaluation as one graph of stages (:mod:`.graph`), in two profiles.

``full`` runs every stage at the budgets the published pages were measured with; ``smoke``
runs the same graph, the same commands and the same code paths at tiny budgets (a few short
episodes, a few iterations), to check in minutes that the whole chain works. Smoke numbers
mean nothing about the method.

The teacher is the shipped file (``artifacts/teacher/teacher.onnx``; ``teacher="chain"``
trains the whole level-teacher chain instead, about 3 h on one core); every model downstream
of it (the students, the baselines, their estimators) is trained by the graph, and the team,
partner and mixed-team stages run the student the graph trained.
"""

from __future__ import annotations

from dataclasses import dataclass

from paint_data.errors import ConfigError
from paint_data.reproduce.graph import Stage

__all__ = ["Profile", "PROFILES", "paper_stages", "collect_stage", "TEACHER_SOURCES",
           "STAGE_NAMES"]

TEACHER_SOURCES = ("shipped", "chain")
SHIPPED_TEACHER = "artifacts/teacher/teacher.onnx"
LEGS_TEACHER = "artifacts/legs/teacher/teacher.onnx"


@dataclass(frozen=True)
class Profile:
    """Budgets of one reproduction profile (every count per cell unless said).

    Attributes:
        dataset_episodes: episodes of the teacher datasets (arm and legs), 20 s each.
        dataset_seconds: their episode length (s).
        test_episodes: episodes of the random-steps test dataset of the ablation.
        eval_episodes: closed-loop evaluation episodes per payload mass (Table II).
        eval_seconds: closed-loop evaluation episode length (s).
        rl_iterations: PPO iterations of Pure RL-4 and Force Est.-4.
        dagger_rounds: DAgger rounds of the PAINT students.
        dagger_episodes: episodes collected per DAgger round.
        student_epochs: offline distillation epochs (most; early stopping may end sooner).
        refit_episodes: episodes per Force Est.-4 estimator round.
        estimator_epochs: most MLP epochs of the estimator ablations.
        histories: H values of the ablations, comma separated.
        team_episodes: episodes per scalability, partner and mixed-team cell.
        team_seconds: their episode length (s).
        team_masses: scalability masses (kg), comma separated.
        large_team_masses: masses of the teams of 6 and 8 (kg), comma separated.
        partner_train_episodes: episodes per partner of the per-partner estimator datasets.
        level_teacher_envs: environments of the level-teacher chain (``teacher="chain"``).
        collect_workers: worker processes of every stage that can use several (collections,
            Table II's jobs, the team, partner and embodiment sweeps); smoke: 1, no process
            pools for a few episodes.
    """

    dataset_episodes: int
    dataset_seconds: float
    test_episodes: int
    eval_episodes: int
    eval_seconds: float
    rl_iterations: int
    dagger_rounds: int
    dagger_episodes: int
    student_epochs: int
    refit_episodes: int
    estimator_epochs: int
    histories: str
    team_episodes: int
    team_seconds: float
    team_masses: str
    large_team_masses: str
    partner_train_episodes: int
    level_teacher_envs: int
    collect_workers: int = 2


PROFILES = {
    "full": Profile(dataset_episodes=512, dataset_seconds=20.0, test_episodes=128,
                    eval_episodes=64, eval_seconds=20.0, rl_iterations=2000, dagger_rounds=3,
                    dagger_episodes=128, student_epochs=40, refit_episodes=256,
                    estimator_epochs=60, histories="1,2,4,8,16", team_episodes=16,
                    team_seconds=20.0, team_masses="12,16,20,24,28",
                    large_team_masses="40,50,60", partner_train_episodes=64, level_teacher_envs=64),
    "smoke": Profile(dataset_episodes=6, dataset_seconds=4.0, test_episodes=2,
                     eval_episodes=1, eval_seconds=3.0, rl_iterations=2, dagger_rounds=1,
                     dagger_episodes=2, student_epochs=2, refit_episodes=4,
                     estimator_epochs=2, histories="1,4", team_episodes=1, team_seconds=3.0,
                     team_masses="20", large_team_masses="40", partner_train_episodes=1,
                     level_teacher_envs=4, collect_workers=1),
}


def collect_stage(name: str, policy: str, episodes: int, seconds: float, seed: int,
                  about: str, *extra: str, inputs: tuple[str, ...] = (),
                  workers: int = 2) -> Stage:
    """A stage collecting a dataset into its directory; a killed one resumes the dataset."""
    return Stage(name, (
        "{python}", "-m", "paint_data.cli", "collect", "--out", "{out}/data", "--policy",
        policy, "--episodes", str(episodes), "--episode-seconds", f"{seconds:g}", "--seed",
        str(seed), "--workers", str(workers), "--formats", "lerobot", *extra), inputs=inputs,
        about=about, resume_args=("--resume",), resume_when="data/meta/info.json")


def _table2(p: Profile, dataset: str, teacher: str, embodiment: str) -> tuple[str, ...]:
    return ("{python}", "pipelines/table2.py", "--dataset", dataset, "--teacher", teacher,
            "--out", "{out}", "--embodiment", embodiment,
            "--episodes", str(p.eval_episodes), "--seconds", f"{p.eval_seconds:g}",
            "--rl-iterations", str(p.rl_iterations), "--dagger-rounds", str(p.dagger_rounds),
            "--dagger-episodes", str(p.dagger_episodes),
            "--student-epochs", str(p.student_epochs),
            "--refit-episodes", str(p.refit_episodes),
            "--refit-iterations", str(max(1, p.rl_iterations // 4)), "--jobs",
            str(p.collect_workers))


def paper_stages(profile: str = "smoke", teacher: str = "shipped") -> list[Stage]:
    """The reproduction graph of ``profile`` (see :data:`PROFILES`), the teacher from
    ``teacher`` (``shipped`` or ``chain``)."""
    if profile not in PROFILES:
        raise ConfigError(f"unknown profile {profile!r}; choose from {', '.join(PROFILES)}")
    if teacher not in TEACHER_SOURCES:
        raise ConfigError(f"unknown teacher source {teacher!r}; choose from "
                          f"{', '.join(TEACHER_SOURCES)}")
    p = PROFILES[profile]
    if teacher == "shipped":
        teacher_stage = Stage("teacher", ("cp", SHIPPED_TEACHER, "{out}/teacher.onnx"),
                              inputs=(SHIPPED_TEACHER,),
                              about="the shipped level teacher (artifacts/teacher/)")
    elif profile == "full":
        teacher_stage = Stage("teacher", ("bash", "-c", (
            "{python} pipelines/level_teacher.py --out {out}/chain && "
            "cp {out}/chain/tilt_band/teacher.onnx {out}/teacher.onnx")),
            inputs=("pipelines/level_teacher.py", "artifacts/teacher/v1/teacher.onnx"),
            about="the level-teacher chain: 12 PPO stages from the first teacher")
    else:
        raise ConfigError(f"--teacher chain trains the level teacher at its published budget "
                          f"(about 3 h); it has no {profile} budget: use --profile full")
    teacher_file = "{teacher}/teacher.onnx"
    student, estimator = "{table2}/paint_8/student.onnx", "{table2}/paint_8/estimator.onnx"
    legs_student = "{legs_table2}/paint_8/student.onnx"
    team = ("--episodes", str(p.team_episodes), "--seconds", f"{p.team_seconds:g}")
    return [
        teacher_stage,
        Stage("teacher_eval", (
            "{python}", "-m", "paint_data.cli", "eval", "--policy", f"teacher:{teacher_file}",
            "--episodes", str(p.eval_episodes), "--episode-seconds", f"{p.eval_seconds:g}",
            "--out", "{out}"), about="the teacher closed loop on the Table II seeds"),
        collect_stage("dataset", f"teacher:{teacher_file}", p.dataset_episodes,
                      p.dataset_seconds, 1, "the teacher's dataset (ramp-hold-ramp, 0-10 kg)",
                      workers=p.collect_workers),
        collect_stage("test_dataset", f"teacher:{teacher_file}", p.test_episodes,
                      p.dataset_seconds, 2, "a random-steps test dataset (the ablation's "
                      "generalisation column)", "--profile", "random-steps",
                      workers=p.collect_workers),
        Stage("table2", _table2(p, "{dataset}/data", teacher_file, "arm"),
              inputs=("pipelines/table2.py",),
              about="Table II: every method trained, evaluated on the same seeds"),
        Stage("estimator_ablation", (
            "{python}", "pipelines/estimator_ablation.py", "--dataset", "{dataset}/data",
            "--test-dataset", "{test_dataset}/data", "--histories", p.histories,
            "--epochs", str(p.estimator_epochs), "--out", "{out}"),
            inputs=("pipelines/estimator_ablation.py",),
            about="the estimator's history ablation (H x MLP, ridge, analytic)"),
        Stage("saliency", (
            "{python}", "-m", "paint_data.cli", "saliency", "--estimator", estimator,
            "--policy", f"teacher:{teacher_file}", "--episodes", str(p.team_episodes),
            "--episode-seconds", f"{max(p.team_seconds, 3.0):g}", "--out", "{out}"),
            about="which arm joints the trained estimator reads, with what lag"),
        Stage("scalability", (
            "{python}", "pipelines/scalability.py", "--student", student, "--estimator",
            estimator, "--teacher", teacher_file, *team, "--masses", p.team_masses,
            "--workers", str(p.collect_workers), "--out", "{out}"),
            inputs=("pipelines/scalability.py",),
            about="one robot vs teams of 2-4, every mass and geometry, zero-shot"),
        Stage("large_teams", (
            "{python}", "pipelines/large_teams.py", "--student", student, "--estimator",
            estimator, "--teacher", teacher_file, *team, "--masses", p.large_team_masses,
            "--workers", str(p.collect_workers), "--out", "{out}"),
            inputs=("pipelines/large_teams.py", "pipelines/scalability.py"),
            about="teams of 6 and 8 on the beam and the table, 40-60 kg, zero-shot"),
        Stage("partners", (
            "{python}", "pipelines/partners.py", "--student", student, "--estimator",
            estimator, "--teacher", teacher_file, *team, "--estimators",
            "--train-episodes", str(p.partner_train_episodes),
            "--test-episodes", str(p.team_episodes), "--workers", str(p.collect_workers),
            "--out", "{out}"),
            inputs=("pipelines/partners.py",),
            about="every partner model x method; the estimator per partner"),
        collect_stage("legs_dataset", f"teacher:{LEGS_TEACHER}", p.dataset_episodes,
                      p.dataset_seconds, 1, "the legs teacher's dataset", "--embodiment",
                      "legs", inputs=(LEGS_TEACHER,), workers=p.collect_workers),
        Stage("legs_table2", _table2(p, "{legs_dataset}/data", LEGS_TEACHER, "legs"),
              inputs=("pipelines/table2.py", LEGS_TEACHER),
              about="Table II of the arm-less legs robot"),
        Stage("embodiment_estimators", (
            "{python}", "pipelines/embodiment_estimators.py", "--policy", "zero", "--episodes",
            str(max(4, p.dataset_episodes // 4)), "--histories", p.histories, "--epochs",
            str(p.estimator_epochs), "--workers", str(p.collect_workers), "--out", "{out}"),
            inputs=("pipelines/embodiment_estimators.py",),
            # zero: no command depends on the wrench, so neither o_trans leaks it
            # (docs/embodiments.md: under admittance the legs' frames carry F/40)
            about="the estimator on legs beside arm proprioception"),
        Stage("mixed_team", (
            "{python}", "pipelines/mixed_team.py", "--arm-student", student,
            "--legs-student", legs_student, *team, "--out", "{out}"),
            inputs=("pipelines/mixed_team.py",),
            about="one arm and one legs robot, each its own student, no communication"),
        Stage("videos", ("bash", "-c", (
            "rm -rf {out}/desk4 {out}/render && "
            "{python} -m paint_data.cli collect --out {out}/desk4 --robots 4 --payload desk "
            f"--mass 16 --policy student:{student} --episodes 1 --episode-seconds "
            f"{p.team_seconds:g} --sim-state --formats lerobot,mcap && "
            "MUJOCO_GL=${{MUJOCO_GL:-egl}} {python} -m paint_data.cli render {out}/desk4 "
            "--episodes 0 --camera top --out {out}/render")),
            about="a four-robot desk episode of the trained student, rendered to MP4"),
    ]


STAGE_NAMES = tuple(stage.name for stage in paper_stages("smoke"))
