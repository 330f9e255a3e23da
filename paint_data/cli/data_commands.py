"""Data commands: collect, inspect, publish."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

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
    PrintConfig,
    Profile,
    Robots,
    Seed,
    TeamPolicies,
    Terrain,
    app,
    console,
    parse_mass_range,
    policy_value,
    print_config,
)
from paint_data.cli.layers import command_config, env_option_paths
from paint_data.cli.options import (
    BACKEND,
    CAMERA,
    COUNT,
    DATASET,
    DATASET_OUT,
    ENVS,
    FORMATS,
    FRAME_SIZE,
    INPUT_DIR,
    POLICY_FILE,
    REPO_ID,
    WORKERS,
    argument,
    option,
)

# collect's options -> CollectConfig fields (the scene options under env)
COLLECT_PATHS = env_option_paths(
    seed=("seed", "env.seed"), **{name: name for name in (
        "policy", "episodes", "workers", "threads", "backend", "ray_address", "formats",
        "batch_size", "label_teacher", "estimator", "estimator_mode", "latched_estimator",
        "sim_state", "video", "video_size", "video_overlay")})


@app.command(rich_help_panel="Datasets")
def collect(
    ctx: typer.Context,
    out: Annotated[Path, option(DATASET_OUT, "Dataset directory (LeRobot v3.0).")],
    policy: TeamPolicies = None,
    episodes: Annotated[int, option(COUNT, "Episodes the dataset should hold.")] = 16,
    workers: Annotated[int, option(WORKERS, "Worker processes (or concurrent Ray tasks).")] = 1,
    threads: Annotated[int | None, option(
        WORKERS, "CPU threads per worker or Ray task, its physics batch and LL (default: the "
                 "CPUs this process may use / --workers, at least 1; 1 per Ray task); the "
                 "dataset is the same at any count.", "--threads")] = None,
    seed: Seed = 0,
    backend: Annotated[str, option(BACKEND, "local or ray.")] = "local",
    ray_address: Annotated[str | None, typer.Option(
        help="Ray cluster address HOST:PORT (the head's GCS port), ray://HOST:PORT or auto; "
             "default starts a local Ray instance.")] = None,
    resume: Annotated[bool, typer.Option(
        "--resume", help="Complete an interrupted run in --out.")] = False,
    formats: Annotated[str, option(FORMATS, "lerobot and/or mcap, comma separated.")] =
        "lerobot,mcap",
    batch_size: Annotated[int, option(ENVS, "Episodes simulated side by side per task.")] = 64,
    label_teacher: Annotated[Path | None, option(
        POLICY_FILE, "Teacher policy file whose action distribution is stored per frame.")] =
        None,
    estimator: EstimatorFile = None,
    estimator_mode: EstimatorMode = "drive",
    latched_estimator: LatchedEstimatorFile = None,
    sim_state: Annotated[bool, typer.Option(
        "--sim-state", help="Record the simulator state of every frame (sim.*, float64) "
                            "for `paint-data replay` and `render`.")] = False,
    video: Annotated[str | None, option(
        CAMERA, "Add a rendered camera as the video feature observation.images.CAMERA: "
                "follow, top or side (needs MUJOCO_GL=egl headless).", "--video")] = None,
    video_size: Annotated[str, option(
        FRAME_SIZE, "Video feature size WIDTHxHEIGHT (pixels).", "--video-size")] = "320x240",
    video_overlay: Annotated[bool, typer.Option(
        "--video-overlay/--no-video-overlay",
        help="Draw the partner's force and a text line into the video (for people); "
             "--no-video-overlay renders the scene alone, for training image policies (the "
             "overlay shows the intent).")] = True,
    terrain: Terrain = "flat",
    payload: Payload = "short",
    robots: Robots = 1,
    embodiment: Embodiment = None,
    partner: Partner = None,
    mass: Mass = None,
    mass_range: MassRange = None,
    profile: Profile = "ramp-hold-ramp",
    episode_seconds: EpisodeSeconds = 20.0,
    history: History = 8,
    config: ConfigFile = None,
    show_config: PrintConfig = False,
    json_out: Json = False,
) -> None:
    """Record rollouts of a policy as a LeRobot v3.0 dataset (and MCAP logs).

    With --robots R a team carries the payload: every per-robot feature holds the R robots'
    values side by side (robot 0 first), observation.privileged.wrench is each robot's
    received wrench and observation.leader.wrench the leader's intent (data/README.md).
    """
    from paint_data.cli.options import parse_size
    from paint_data.collect.run import CollectConfig
    from paint_data.collect.run import collect as run_collect

    cfg = command_config(CollectConfig, ctx, config, dict(
        policy=policy_value(policy),
        episodes=episodes, workers=workers, threads=threads, seed=seed, backend=backend,
        ray_address=ray_address, formats=tuple(f for f in formats.split(",") if f),
        batch_size=batch_size,
        label_teacher=None if label_teacher is None else str(label_teacher),
        estimator=None if estimator is None else str(estimator), estimator_mode=estimator_mode,
        latched_estimator=None if latched_estimator is None else str(latched_estimator),
        sim_state=sim_state, video=video, video_size=parse_size(video_size, "--video-size"),
        video_overlay=video_overlay,
        terrain=terrain, payload=payload, robots=robots, embodiment=embodiment,
        partner=partner, mass=mass, mass_range=parse_mass_range(mass_range), profile=profile,
        episode_seconds=episode_seconds, history=history), COLLECT_PATHS,
        fixed={"out": str(out), "resume": resume, "env.num_envs": 1})
    if show_config:
        print_config(cfg)
        return
    episodes = cfg.episodes
    progress = Progress(TextColumn("[bold]collect"), BarColumn(),
                        TextColumn("{task.completed}/{task.total} episodes"),
                        TextColumn("{task.fields[rate]}"), TimeRemainingColumn(),
                        console=console, transient=True)
    with progress:
        task = progress.add_task("collect", total=episodes, rate="")
        import time

        start = time.perf_counter()

        def update(done_episodes: int, frames: int) -> None:
            elapsed = time.perf_counter() - start
            progress.update(task, completed=done_episodes,
                            rate=f"{frames / max(elapsed, 1e-9):,.0f} frames/s")

        summary = run_collect(cfg, progress=update)
    if json_out:
        print(json.dumps(summary))
        return
    Console().print(f"{summary['out']}: {summary['episodes']} episodes, {summary['frames']} "
                    f"frames ({summary['new_episodes']} new, "
                    f"{summary['frames_per_s']:,.0f} frames/s)")
    if summary.get("ray", {}).get("nodes"):
        report = summary["ray"]
        Console().print(f"ray: {len(report['nodes'])} nodes, tasks per node "
                        + ", ".join(f"{node[:8]} {count}" for node, count in
                                    report["tasks_per_node"].items())
                        + f"; {len(report['retried_tasks'])} tasks retried"
                        + "".join(f" (first episode {task['first']}: {len(task['nodes'])} "
                                  f"attempts)" for task in report["retried_tasks"]))


@app.command(rich_help_panel="Datasets")
def inspect(
    path: Annotated[Path, argument(INPUT_DIR, "Dataset directory.")],
    json_out: Json = False,
) -> None:
    """Summarise a dataset and validate its layout; exit 2 naming every problem found."""
    from paint_data.datasets.inspect import inspect_dataset

    report = inspect_dataset(path)
    if json_out:
        print(json.dumps(report))
    else:
        if "episodes" in report:
            Console().print(f"{path}: {report['episodes']} episodes, {report['frames']} frames "
                            f"at {report['fps']} fps")
            Console().print("features: " + ", ".join(
                f"{k} {tuple(v)}" for k, v in report["features"].items()))
        if "terminations" in report:
            Console().print(f"terminations: {report['terminations']}")
            hist = report["mass_histogram"]
            Console().print("payload mass (kg): " + "  ".join(
                f"{lo:g}-{lo + 1:g}: {c}" for lo, c in zip(hist["bins_kg"], hist["counts"])))
    for problem in report["problems"]:
        console.print(f"[red]error:[/red] {problem}", highlight=False, soft_wrap=True)
    if report["problems"]:
        raise typer.Exit(2)


@app.command(rich_help_panel="Datasets")
def publish(
    path: Annotated[Path, argument(DATASET, "Dataset directory.")],
    repo_id: Annotated[str, option(REPO_ID, "Hub dataset id, ORG/NAME.")],
    private: Annotated[bool, typer.Option("--private", help="Create a private repo.")] = False,
    dry_run: Annotated[bool, typer.Option(
        "--dry-run", help="Validate and list what would be uploaded.")] = False,
    json_out: Json = False,
) -> None:
    """Write a dataset card and upload the dataset to the Hugging Face Hub."""
    from paint_data.datasets.publish import publish as run_publish

    result = run_publish(path, repo_id, private=private, dry_run=dry_run)
    if json_out:
        print(json.dumps(result))
        return
    verb = "uploaded" if result["uploaded"] else "would upload"
    Console().print(f"{verb} {len(result['files'])} files ({result['bytes'] / 1e6:.1f} MB) "
                    f"to {repo_id}{' (private)' if private else ''}")
    if not result["uploaded"]:
        for name in result["files"]:
            Console().print(f"  {name}")
