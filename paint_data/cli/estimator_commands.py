"""Estimator and student commands: train-estimator, saliency, train-student."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

from paint_data.cli.common import (
    EstimatorMode,
    Json,
    PolicyName,
    PrintConfig,
    Seed,
    Threads,
    app,
    console,
    invocation,
    print_config,
)
from paint_data.cli.layers import command_config
from paint_data.cli.options import (
    CONFIG_FILE,
    COUNT,
    COUNT_OR_ZERO,
    DATASET,
    ENVS,
    ENVS_OR_ZERO,
    ESTIMATOR_FILE,
    ESTIMATOR_KIND,
    HISTORY,
    KL_WEIGHT,
    LINK_MASS_SCALE,
    MASS,
    OBJECTIVE,
    OUTPUT_DIR,
    POLICY_FILE,
    ROBOT_VIEW,
    SALIENCY_DURATION,
    SEED,
    option,
)


@app.command("train-estimator", rich_help_panel="Simulate, train, evaluate")
def train_estimator_command(
    ctx: typer.Context,
    dataset: Annotated[list[Path], option(
        DATASET, "Training dataset (from `collect`); repeat to train on several as one "
                 "(DAgger rounds).")],
    out: Annotated[Path, option(OUTPUT_DIR, "Run directory: estimator.onnx, metrics.json, "
                                            "summary.md, loss.png.")],
    history: Annotated[int | None, option(
        HISTORY, "H, frames of o_trans per window [default: 8].")] = None,
    kind: Annotated[str | None, option(
        ESTIMATOR_KIND, "mlp (the paper's estimator), ridge, or analytic (Eq. 3-4, no "
                        "training) [default: mlp].")] = None,
    epochs: Annotated[int | None, option(COUNT, "Most MLP epochs; early stopping on the "
                                                "validation episodes [default: 60].")] = None,
    seed: Annotated[int | None, option(SEED, "Split and training seed [default: 0].")] = None,
    test_dataset: Annotated[Path | None, option(
        DATASET, "Another dataset evaluated in full, e.g. a random-steps collection.")] = None,
    link_mass_scale: Annotated[float | None, option(
        LINK_MASS_SCALE, "analytic: factor on the model's arm link masses [default: 1.0, "
                         "exact].")] = None,
    config: Annotated[Path | None, option(
        CONFIG_FILE, "YAML file of EstimatorTrainConfig fields (a run's config.yaml); only "
                     "typed options override it.",
        "--config")] = None,
    robot: Annotated[str | None, option(
        ROBOT_VIEW, "Team datasets: train on robot K's view (its o_trans and the wrench it "
                    "received) or 'all' robots' views pooled [default: 0].")] = None,
    show_config: PrintConfig = False,
    json_out: Json = False,
) -> None:
    """Train an intent estimator on o_trans histories; report its errors per mass and phase.

    Train / validation / test are split by episode; --kind ridge and analytic are the baselines.
    """
    from paint_data.models.train_estimator import EstimatorTrainConfig, train_estimator

    options = {"history": history, "kind": kind, "epochs": epochs, "seed": seed,
               "link_mass_scale": link_mass_scale, "robot": robot,
               "test_dataset": None if test_dataset is None else str(test_dataset)}
    datasets = [str(d) for d in dataset]
    cfg = command_config(EstimatorTrainConfig, ctx, config, options, {k: k for k in options}, {
        "dataset": datasets[0] if len(datasets) == 1 else datasets, "out": str(out)})
    if show_config:
        print_config(cfg)
        return
    command = invocation()
    progress = Progress(TextColumn("[bold]train-estimator"), BarColumn(),
                        TextColumn("epoch {task.completed}/{task.total}"),
                        TextColumn("{task.fields[loss]}"), TimeRemainingColumn(),
                        console=console, transient=True)
    with progress:
        task = progress.add_task("fit", total=cfg.epochs if cfg.kind == "mlp" else 1, loss="")

        def update(epoch: int, record: dict) -> None:
            loss = f"val {record['val_loss']:.2f}" if "val_loss" in record else ""
            progress.update(task, completed=epoch, loss=loss)

        result = train_estimator(cfg, progress=update, command=command)
    test = result["test"]
    if json_out:
        print(json.dumps({"history": result["history"], "kind": result["kind"], "test": {
            "force_mae_n": test["force_mae_n"], "torque_mae_nm": test["torque_mae_nm"],
            "per_mass": {k: {"force_mae_n": v["force_mae_n"], "torque_mae_nm": v["torque_mae_nm"]}
                         for k, v in test["per_mass"].items()},
            "per_phase": test.get("per_phase", {})}}))
        return
    Console().print((Path(cfg.out) / "summary.md").read_text())


@app.command("saliency", rich_help_panel="Simulate, train, evaluate")
def saliency_command(
    estimator: Annotated[Path, option(ESTIMATOR_FILE, "Estimator file (.onnx).")],
    out: Annotated[Path, option(OUTPUT_DIR, "Output folder: saliency.png, components.png, "
                                            "saliency.json, saliency.md.")],
    policy: PolicyName = "admittance",
    episodes: Annotated[int, option(ENVS, "Episodes averaged.")] = 8,
    mass: Annotated[float, option(MASS, "Payload mass (kg).")] = 4.0,
    episode_seconds: Annotated[float, option(
        SALIENCY_DURATION, "Episode length (s), at least 3 s (one sequential-steps "
                           "schedule).")] = 12.0,
    estimator_mode: EstimatorMode = "observe",
    seed: Seed = 0,
    json_out: Json = False,
) -> None:
    """Which arm joints the estimator reads for Fx, Fy and tau_z, and with what lag.

    Gradient saliency over a sequential-steps schedule.
    """
    from paint_data.eval.saliency import markdown, plot_components, plot_saliency, saliency_run
    from paint_data.formats.estimator_file import load_estimator
    from paint_data.policies import check_policy_name

    model = load_estimator(estimator)
    check_policy_name(policy)
    with console.status("saliency: simulating and differentiating"):
        result = saliency_run(model, policy=policy, episodes=episodes, mass_kg=mass,
                              episode_seconds=episode_seconds, seed=seed,
                              estimator_mode=estimator_mode)
    out.mkdir(parents=True, exist_ok=True)
    plot_saliency(result, out / "saliency.png")
    plot_components(result, out / "components.png")
    summary = {**result["summary"], "config": result["config"], "estimator": str(estimator)}
    (out / "saliency.json").write_text(json.dumps(summary, indent=2))
    (out / "saliency.md").write_text(markdown(result["summary"]))
    if json_out:
        print(json.dumps(summary))
        return
    Console().print(markdown(result["summary"]))
    Console().print(f"written: {out / 'saliency.png'}, {out / 'components.png'}")


@app.command("train-student", rich_help_panel="Simulate, train, evaluate")
def train_student_command(
    ctx: typer.Context,
    dataset: Annotated[list[Path], option(
        DATASET, "Dataset(s) with teacher labels (a teacher acted, or --label-teacher).")],
    out: Annotated[Path, option(OUTPUT_DIR, "Run directory: student.onnx, metrics.json, "
                                            "curve.png, DAgger rounds.")],
    history: Annotated[int, option(HISTORY, "H of o_trans the student reads.")] = 8,
    estimator: Annotated[Path | None, option(
        ESTIMATOR_FILE, "Frozen estimator file; default trains one jointly (Eq. 8).")] = None,
    objective: Annotated[str, option(
        OBJECTIVE, "kl (PAINT) or mse (BC distillation of the teacher's mean).")] = "kl",
    no_estimator: Annotated[bool, typer.Option(
        "--no-estimator", help="No beta_est input (the BC baseline).")] = False,
    teacher: Annotated[Path | None, option(
        POLICY_FILE, "Teacher policy file labelling the DAgger rounds.")] = None,
    dagger_rounds: Annotated[int, option(COUNT_OR_ZERO, "DAgger rounds after offline KL.")] = 0,
    dagger_partner_teacher: Annotated[Path | None, option(
        POLICY_FILE, "Second teacher file labelling the led DAgger collections "
                     "(dagger_partner_share); default: --teacher.")] = None,
    dagger_episodes: Annotated[int, option(COUNT, "Episodes collected per round.")] = 128,
    epochs: Annotated[int, option(COUNT, "Most offline epochs.")] = 40,
    eval_episodes: Annotated[int, option(
        ENVS_OR_ZERO, "Closed-loop episodes per mass after each phase (0: skip).")] = 8,
    rl_finetune: Annotated[bool, typer.Option(
        "--rl-finetune", help="Then continue with PPO plus lambda_KL * KL to the teacher "
                              "in the loss (Eq. 9); needs --teacher.")] = False,
    rl_iterations: Annotated[int, option(COUNT, "PPO iterations of --rl-finetune.")] = 300,
    kl_weight: Annotated[float, option(KL_WEIGHT, "lambda_KL of --rl-finetune.")] = 1.0,
    seed: Seed = 0,
    threads: Threads = None,
    config: Annotated[Path | None, option(
        CONFIG_FILE, "YAML file of StudentConfig fields (a run's config.yaml; environment "
                     "fields at the top level or under env:); only typed options override it.",
        "--config")] = None,
    show_config: PrintConfig = False,
    json_out: Json = False,
) -> None:
    """Distil the deployable student pi_S(o_trans, beta_est) from the teacher (KL, DAgger).

    Offline closed-form KL to the teacher's stored Gaussian, then DAgger rounds and optionally
    RL fine-tuning; each phase is evaluated closed loop.
    """
    from paint_data.errors import ConfigError
    from paint_data.models.student import train_student
    from paint_data.models.student_config import StudentConfig
    from paint_data.threads import resolve_threads

    if rl_finetune and (teacher is None or no_estimator):
        raise ConfigError("--rl-finetune needs --teacher PATH and a student with an estimator")

    options = {"history": history, "estimator": None if estimator is None else str(estimator),
               "objective": objective, "no_estimator": not no_estimator,
               "teacher": None if teacher is None else str(teacher),
               "dagger_rounds": dagger_rounds, "dagger_episodes": dagger_episodes,
               "dagger_partner_teacher": None if dagger_partner_teacher is None
               else str(dagger_partner_teacher),
               "epochs": epochs, "eval_episodes": eval_episodes, "seed": seed,
               "threads": resolve_threads(threads)}
    cfg = command_config(StudentConfig, ctx, config, options,
                         {**{k: k for k in options}, "no_estimator": "use_estimator"},
                         {"dataset": [str(d) for d in dataset], "out": str(out)})
    if show_config:
        print_config(cfg)
        return
    command = invocation()
    with console.status("train-student") as status:
        def update(phase: str, epoch: int, record: dict) -> None:
            status.update(f"train-student: {phase} epoch {epoch}, validation loss "
                          f"{record['val_loss']:.4f}")

        result = train_student(cfg, command=command, progress=update)
    if rl_finetune:
        from paint_data.models.finetune import FinetuneConfig
        from paint_data.models.finetune import rl_finetune as run_finetune

        with console.status(f"train-student: RL fine-tuning, {rl_iterations} PPO iterations"):
            result["rl_finetune"] = run_finetune(FinetuneConfig(
                student=str(out), teacher=str(teacher), out=str(out / "rl_finetune"),
                iterations=rl_iterations, kl_weight=kl_weight, seed=seed,
                eval_episodes=eval_episodes, threads=cfg.threads), command=command)
    if json_out:
        print(json.dumps({"student": result["student"], "phases": result["phases"],
                          "rl_finetune": result.get("rl_finetune")}))
        return
    for phase in result["phases"]:
        loop = phase["closed_loop"]
        text = "" if loop is None else "  " + "  ".join(
            f"{m} kg: lin {v['lin_tracking_error']:.3f} m/s, align {v['intent_alignment']:.2f}"
            for m, v in loop.items())
        Console().print(f"{phase['phase']}: {phase['frames']} frames, "
                        f"{phase['seconds']:.0f} s{text}")
    Console().print(f"student: {result['student']}")
    if "rl_finetune" in result:
        Console().print(f"RL fine-tuned: {result['rl_finetune']['student_rl']}")
