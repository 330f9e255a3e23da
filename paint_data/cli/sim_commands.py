"""Simulation commands: assets, demo, envelope, eval, train-teacher."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from paint_data.cli.common import (
    ConfigFile,
    Embodiment,
    EpisodeSeconds,
    EstimatorFile,
    EstimatorMode,
    History,
    Json,
    LatchedEstimatorFile,
    Mass,
    MassRange,
    Partner,
    Payload,
    PolicyName,
    PrintConfig,
    Profile,
    Robots,
    Seed,
    TeamPolicies,
    Terrain,
    Threads,
    app,
    console,
    invocation,
    parse_mass_range,
    policy_value,
    print_config,
    progress_bar,
)
from paint_data.cli.layers import command_config, env_option_paths
from paint_data.cli.options import (
    CONFIG_FILE,
    COUNT,
    DATASET,
    DURATION,
    ENVS,
    ESTIMATOR_FILE,
    HISTORY,
    INPUT_DIR,
    MASS_LIST,
    OUTPUT_DIR,
    OUTPUT_FILE,
    POLICY_FILE,
    SEED,
    TEAM_EMBODIMENTS,
    TEXT,
    argument,
    option,
)
from paint_data.errors import ConfigError
from paint_data.threads import resolve_threads
from paint_data.validation import parse_masses

EVAL_PATHS = env_option_paths(seed=("seed", "env.seed"), policy="policy", masses="masses",
                              episodes="episodes", estimator="estimator",
                              estimator_mode="estimator_mode",
                              latched_estimator="latched_estimator")


@app.command(rich_help_panel="Simulate, train, evaluate")
def assets(check: Annotated[bool, typer.Option(
        "--check", help="Only verify the cache; never download.")] = False) -> None:
    """Fetch and verify the judo-rai robot model and locomotion policy (cached)."""
    from paint_data.assets import check_assets, ensure_assets

    found = check_assets() if check else ensure_assets(quiet=False)
    console.print(f"assets ok in {found.root} (judo-rai 0.1.0, MIT; sha256 verified)")


@app.command(rich_help_panel="Simulate, train, evaluate")
def demo(
    ctx: typer.Context,
    policy: PolicyName = "admittance",
    episodes: Annotated[int, option(ENVS, "Episodes, simulated side by side.")] = 4,
    terrain: Terrain = "flat",
    payload: Payload = "short",
    mass: Mass = None,
    mass_range: MassRange = None,
    profile: Profile = "ramp-hold-ramp",
    episode_seconds: EpisodeSeconds = 10.0,
    history: History = 8,
    seed: Seed = 0,
    out: Annotated[Path, option(OUTPUT_DIR, "Output folder for episode.png, metrics.json.")] =
        Path("runs/demo"),
    config: ConfigFile = None,
    show_config: PrintConfig = False,
    json_out: Json = False,
) -> None:
    """Simulate short transport episodes; print their metrics and plot the first one."""
    from paint_data.eval.demo import run_demo
    from paint_data.eval.evaluate import UNITS
    from paint_data.sim.env_config import EnvConfig

    cfg = command_config(EnvConfig, ctx, config, dict(
        terrain=terrain, payload=payload, mass=mass, mass_range=parse_mass_range(mass_range),
        profile=profile, episode_seconds=episode_seconds, history=history, seed=seed,
        episodes=episodes), env_option_paths("", episodes="num_envs"), env_path="")
    if show_config:
        print_config(cfg)
        return
    episodes, terrain, payload = cfg.num_envs, cfg.terrain.kind, cfg.payload.preset
    profile, episode_seconds = cfg.profile.name, cfg.episode_seconds
    with progress_bar() as bar:
        task = bar.add_task(f"{policy}: {episodes} episodes", total=cfg.max_steps)
        result = run_demo(cfg, policy, out, progress=lambda k, n: bar.update(task, completed=k))
    if json_out:
        print(json.dumps({"policy": policy, **result["metrics"]}))
        return
    table = Table(title=f"{policy}, {episodes} episodes of {episode_seconds:g} s "
                        f"({terrain}, {payload}, {profile})")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for name, value in result["metrics"].items():
        table.add_row(name, f"{value:.3f} {UNITS[name]}")
    Console().print(table)
    outcomes = ", ".join(f"{e['mass_kg']:.1f} kg: {e['termination']}" for e in result["episodes"])
    Console().print(f"episodes: {outcomes}")
    Console().print(f"figure: {result['figure']}   metrics: {out / 'metrics.json'}")
    data = result["dataset"]
    Console().print(f"dataset: {data['path']} ({data['episodes']} episodes, {data['frames']} "
                    "frames, LeRobot v3.0 + MCAP; `paint-data inspect` it)")


@app.command(rich_help_panel="Simulate, train, evaluate")
def envelope(
    masses: Annotated[str, option(MASS_LIST, "Payload masses (kg), comma separated.")] =
        "0,5,10",
    seconds: Annotated[float, option(DURATION, "Seconds each command is held.")] = 8.0,
    terrain: Terrain = "flat",
    out: Annotated[Path | None, option(OUTPUT_FILE, "Write every row as JSON here.")] = None,
    json_out: Json = False,
) -> None:
    """Measure which constant base commands the LL follows without falling."""
    from paint_data.sim.envelope import envelope_summary, measure_envelope
    from paint_data.sim.terrain import TerrainConfig

    mass_list = parse_masses(masses, "--masses")
    from paint_data.sim.envelope import DEFAULT_GRID

    count = len(DEFAULT_GRID["vx"]) * len(DEFAULT_GRID["vy"]) * len(DEFAULT_GRID["wz"])
    console.print(f"holding {count} commands for {seconds:g} s at each of {len(mass_list)} "
                  "payload masses ...")
    rows = measure_envelope(mass_list, seconds=seconds, terrain=TerrainConfig(kind=terrain))
    if out:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(rows, indent=1))
    summary = envelope_summary(rows, mass_list)
    if json_out:
        print(json.dumps(summary))
        return
    table = Table(title=f"LL command envelope ({terrain}, {seconds:g} s per command)")
    for column in ("payload (kg)", "fell", "fell inside default clip", "min speed ratio inside",
                   "min yaw ratio inside"):
        table.add_column(column, justify="right")
    for mass, entry in summary.items():
        table.add_row(mass, f"{entry['falls']}/{entry['commands']}",
                      f"{entry['falls_inside']}/{entry['commands_inside']}",
                      f"{entry['min_speed_ratio_inside']:.2f}",
                      f"{entry['min_yaw_ratio_inside']:.2f}")
    Console().print(table)


@app.command("eval", rich_help_panel="Simulate, train, evaluate")
def eval_command(
    ctx: typer.Context,
    policy: TeamPolicies = None,
    masses: Annotated[str, option(MASS_LIST, "Payload masses (kg), comma separated.")] =
        "2,4,8",
    episodes: Annotated[int, option(ENVS, "Episodes per mass.")] = 8,
    terrain: Terrain = "flat",
    payload: Payload = "short",
    robots: Robots = 1,
    embodiment: Embodiment = None,
    team_embodiments: Annotated[str | None, option(
        TEAM_EMBODIMENTS, "A mixed team: one embodiment per robot, robot 0 first (arm,legs on "
                          "--payload long, end to end; sets --robots); each robot's --policy "
                          "is built for its own embodiment.", "--team-embodiments")] = None,
    partner: Partner = None,
    profile: Profile = "ramp-hold-ramp",
    episode_seconds: EpisodeSeconds = 20.0,
    history: History = 8,
    seed: Seed = 0,
    out: Annotated[Path | None, option(OUTPUT_DIR, "Write metrics.json and metrics.md here.")] =
        None,
    estimator: EstimatorFile = None,
    estimator_mode: EstimatorMode = "drive",
    latched_estimator: LatchedEstimatorFile = None,
    config: ConfigFile = None,
    show_config: PrintConfig = False,
    threads: Threads = None,
    json_out: Json = False,
    from_dataset: Annotated[Path | None, option(
        DATASET, "Recompute the metrics from a collected dataset's recorded frames instead "
        "of simulating (episodes grouped by payload mass).", "--from-dataset")] = None,
) -> None:
    """Closed-loop Table II metrics per payload mass (same episode seeds for every policy).

    With --estimator the policy acts on the estimated intent and the online force / torque
    estimation errors are reported as well. With --robots R a team carries the payload, each
    robot running its own copy of the policy (or its own --policy) on its own observation;
    the team metrics (intent and payload alignment, spacing CoV, tilt, success, falls per
    robot) are reported beside each robot's Table II metrics, averaged. With --from-dataset
    nothing is simulated: the same metrics are computed from what a dataset recorded (each
    episode's last step left out).
    """
    from paint_data.config import CONFIG_FILE_NAME, write_config
    from paint_data.eval.config import EvalConfig
    from paint_data.eval.evaluate import evaluate, evaluate_dataset, markdown_table

    if from_dataset is not None:
        result = evaluate_dataset(from_dataset, out=out)
        if json_out:
            print(json.dumps({key: result[key] for key in
                              ("policy", "dataset", "per_mass", "per_mass_se")}))
        else:
            Console().print(markdown_table([result]))
        return
    fixed = {"env.num_envs": 1, "env.nthread": resolve_threads(threads)}
    if team_embodiments is not None:
        if embodiment is not None:
            raise ConfigError("give --embodiment (every robot) or --team-embodiments (one per "
                              "robot), not both")
        if robots not in (1, len(team_embodiments)):  # a tuple: parsed by its option kind
            raise ConfigError(f"--robots {robots} but --team-embodiments names "
                              f"{len(team_embodiments)} robots; leave --robots out")
        fixed["env.robots"] = len(team_embodiments)
    cfg = command_config(EvalConfig, ctx, config, dict(
        policy=policy_value(policy),
        masses=parse_masses(masses, "--masses"), episodes=episodes, seed=seed,
        estimator=None if estimator is None else str(estimator), estimator_mode=estimator_mode,
        latched_estimator=None if latched_estimator is None else str(latched_estimator),
        terrain=terrain, payload=payload, robots=robots, embodiment=embodiment,
        team_embodiments=team_embodiments, partner=partner, profile=profile,
        episode_seconds=episode_seconds, history=history), EVAL_PATHS, fixed)
    if show_config:
        print_config(cfg)
        return
    base, policies, mass_list = cfg.env, cfg.policies, list(cfg.masses)
    with progress_bar() as bar:
        task = bar.add_task(f"{'+'.join(policies)}", total=len(mass_list) * base.max_steps)
        result = evaluate(policies, base, mass_list, cfg.episodes, cfg.seed, out,
                          progress=lambda k, step, total: bar.update(
                              task, completed=k * total + step), estimator=cfg.estimator,
                          estimator_mode=cfg.estimator_mode,
                          latched_estimator=cfg.latched_estimator)
    if out is not None:
        write_config(out / CONFIG_FILE_NAME, cfg, header=f"resolved config of: {invocation()}")
    if json_out:
        print(json.dumps({key: result[key] for key in ("policy", "per_mass", "per_mass_se")}))
        return
    Console().print(markdown_table([result]))
    if out:
        Console().print(f"written: {out / 'metrics.json'}, {out / 'metrics.md'}")


@app.command("train-teacher", rich_help_panel="Simulate, train, evaluate")
def train_teacher_command(
    ctx: typer.Context,
    out: Annotated[Path, option(OUTPUT_DIR, "Run directory.")],
    iterations: Annotated[int | None, option(COUNT, "PPO iterations [default: 1000].")] = None,
    envs: Annotated[int | None, option(
        ENVS, "Environments, a quarter on rough terrain [default: 64].")] = None,
    seed: Annotated[int | None, option(SEED, "Seed [default: 0].")] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Continue from the newest "
                                                         "checkpoint in --out.")] = False,
    history: Annotated[int | None, option(HISTORY, "H of o_trans [default: 8].")] = None,
    pure_rl: Annotated[bool, typer.Option(
        "--pure-rl", help="Train the Pure RL baseline instead: PPO on o_trans alone (no "
                          "wrench); exports pure_rl.onnx, a student-kind policy file.")] = False,
    estimator: Annotated[Path | None, option(
        ESTIMATOR_FILE, "Train the Force-Estimator baseline: the actor reads this estimator's "
                        "output instead of the true wrench; exports force_estimator.onnx "
                        "(estimator inside).", "--estimator")] = None,
    estimator_online: Annotated[bool, typer.Option(
        "--estimator-online", help="With --estimator: keep training the estimator inside "
                                   "the PPO loop on the policy's own rollouts (supervised on "
                                   "the true wrench); writes estimator_online.onnx.")] = False,
    init_teacher: Annotated[Path | None, option(
        POLICY_FILE, "Start from this teacher file's actor exactly (same embodiment and H) "
                     "instead of the behaviour-cloning warm start, the critic training alone "
                     "for the first 100 iterations: e.g. to continue a teacher under another "
                     "reward (--config).", "--init-teacher")] = None,
    embodiment: Embodiment = None,
    config: Annotated[Path | None, option(
        CONFIG_FILE, "YAML file of TeacherConfig fields (a run's config.yaml; environment fields "
                     "at the top level or under env:); only typed options override it.",
        "--config")] = None,
    threads: Threads = None,
    show_config: PrintConfig = False,
    json_out: Json = False,
) -> None:
    """Train the privileged teacher with PPO (rsl_rl); export teacher.onnx."""
    from paint_data.models.teacher import train_teacher
    from paint_data.models.teacher_config import TeacherConfig

    options = {"iterations": iterations, "envs": envs, "seed": seed, "history": history,
               "pure_rl": not pure_rl, "estimator_online": estimator_online,
               "estimator": None if estimator is None else str(estimator),
               "embodiment": embodiment, "threads": resolve_threads(threads),
               "init_teacher": None if init_teacher is None else str(init_teacher)}
    config = command_config(TeacherConfig, ctx, config, options,
                            {**{k: k for k in options}, "pure_rl": "privileged"},
                            {"out": str(out), "resume": resume})
    if show_config:
        print_config(config)
        return
    summary = train_teacher(config, command=invocation())
    if json_out:
        print(json.dumps(summary))
        return
    Console().print(f"policy: {summary['teacher']} ({summary['iterations']} iterations, "
                    f"{summary['env_steps']:,} env steps, {summary['env_steps_per_s']:,.0f} "
                    f"steps/s on {summary['threads']} threads, "
                    f"{summary['total_seconds'] / 60:.1f} min)")


@app.command("latched-teacher", rich_help_panel="Simulate, train, evaluate")
def latched_teacher_command(
    open_teacher: Annotated[Path, option(
        POLICY_FILE, "Teacher file a robot runs while its oscillation latch is open (alone, "
                     "or led by a partner).", "--open")],
    latched_teacher: Annotated[Path, option(
        POLICY_FILE, "Teacher file it runs once the latch trips (locked to teammates through "
                     "the payload).", "--latched")],
    out: Annotated[Path, option(OUTPUT_FILE, "The pair's policy file (.onnx).", "--out")],
) -> None:
    """Write one teacher file holding two teachers, switched per robot by the oscillation
    latch (run it with --config setting env.oscillation_lowpass_s; docs/teams.md, "A tenth
    probe")."""
    from paint_data.models.latched_pair import write_latched_pair

    if out.suffix != ".onnx":
        raise ConfigError(f"--out {out}: a policy file ends in .onnx")
    path = write_latched_pair(open_teacher, latched_teacher, out, produced_by=invocation())
    Console().print(f"written: {path} (teacher:{path} reads wrench_latched)")


@app.command("report", rich_help_panel="Simulate, train, evaluate")
def report_command(
    runs: Annotated[list[Path], argument(INPUT_DIR, "Run directories (eval --out, "
                                                    "train-estimator, train-student, "
                                                    "train-teacher, saliency, pipelines).")],
    out: Annotated[Path, option(OUTPUT_FILE, "HTML file to write.")] = Path("report.html"),
    title: Annotated[str, option(TEXT, "Report title.")] = "paint-data report",
) -> None:
    """One self-contained HTML report of run directories; opens without a server.

    Tables, traces, per-mass bars, saliency figures and provenance.
    """
    from paint_data.eval.report import build_report

    path = build_report(runs, out, title)
    console.print(f"written: {path} ({path.stat().st_size / 1e6:.1f} MB)")
