"""``paint-data``: the command line, a thin layer over the library.

Every error a user can cause prints one line (``error: ...``) and exits with status 2.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table
from typer._click import exceptions as click_exceptions  # typer vendors click

from paint_data.errors import ConfigError, PaintDataError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="PAINT cooperative-transport data pipeline: simulate, collect, train, "
                       "evaluate.")
bench_app = typer.Typer(no_args_is_help=True, help="Throughput benchmarks (ratios, one run).")
app.add_typer(bench_app, name="bench")
console = Console(stderr=True)

# Scene options: the same names on every command that builds an environment.
Terrain = Annotated[str, typer.Option(help="Ground: flat, rough or steps.")]
Payload = Annotated[str, typer.Option(help="Payload preset: short (0.8 m) or long (1.6 m).")]
Mass = Annotated[float | None, typer.Option(help="Fixed payload mass (kg).")]
MassRange = Annotated[str | None, typer.Option(
    "--mass-range", help="Payload mass drawn per episode from LO,HI (kg); default 0,10.")]
Profile = Annotated[str, typer.Option(
    help="Partner intent: ramp-hold-ramp, sequential-steps or random-steps.")]
EpisodeSeconds = Annotated[float, typer.Option(help="Episode length T (s).")]
History = Annotated[int, typer.Option(help="H, frames of arm proprioception in o_trans.")]
Seed = Annotated[int, typer.Option(help="Seed; the same seed repeats a run exactly.")]
ConfigFile = Annotated[Path | None, typer.Option(
    "--config", help="YAML file of EnvConfig fields; command-line options override it.")]
Json = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout.")]
PolicyName = Annotated[str, typer.Option("--policy", help="Acting policy: zero, admittance, "
                                                        "damped-arm, teacher:PATH or "
                                                        "student:PATH.")]


def _parse_range(text: str) -> tuple[float, float]:
    try:
        low, high = (float(v) for v in text.split(","))
    except ValueError:
        raise ConfigError(f"--mass-range must be LO,HI in kg, got {text!r}") from None
    return low, high


def env_config(*, terrain: str, payload: str, mass: float | None, mass_range: str | None,
               profile: str, episode_seconds: float, history: int, seed: int,
               num_envs: int, config_file: Path | None = None, **extra):
    """Build an EnvConfig from a YAML file (optional) and the shared command-line options."""
    from paint_data.config import from_dict, load_config
    from paint_data.sim.env import EnvConfig
    from paint_data.sim.profiles import ProfileConfig
    from paint_data.sim.scene import PayloadConfig
    from paint_data.sim.terrain import TerrainConfig

    base = load_config(EnvConfig, config_file) if config_file else EnvConfig()
    if mass is not None and mass_range is not None:
        raise ConfigError("give either --mass or --mass-range, not both")
    overrides = dict(
        num_envs=num_envs, history=history, episode_seconds=episode_seconds, seed=seed,
        terrain=TerrainConfig(**{**vars(base.terrain), "kind": terrain}),
        payload=PayloadConfig(preset=payload, mass_kg=mass if mass is not None else 4.0),
        profile=ProfileConfig(**{**vars(base.profile), "name": profile}),
        mass_range_kg=None if mass is not None else (
            _parse_range(mass_range) if mass_range else base.mass_range_kg),
        **extra)
    merged = {**{k: v for k, v in vars(base).items()}, **overrides}
    return from_dict(EnvConfig, merged)


def _progress() -> Progress:
    return Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                    TextColumn("{task.completed}/{task.total} steps"), TimeRemainingColumn(),
                    console=console, transient=True)


@app.command()
def assets(check: Annotated[bool, typer.Option(
        "--check", help="Only verify the cache; never download.")] = False) -> None:
    """Fetch and verify the judo-rai robot model and locomotion policy (cached)."""
    from paint_data.assets import check_assets, ensure_assets

    found = check_assets() if check else ensure_assets(quiet=False)
    console.print(f"assets ok in {found.root} (judo-rai 0.1.0, MIT; sha256 verified)")


@app.command()
def demo(
    policy: PolicyName = "admittance",
    episodes: Annotated[int, typer.Option(help="Episodes, simulated side by side.")] = 4,
    terrain: Terrain = "flat",
    payload: Payload = "short",
    mass: Mass = None,
    mass_range: MassRange = None,
    profile: Profile = "ramp-hold-ramp",
    episode_seconds: EpisodeSeconds = 10.0,
    history: History = 8,
    seed: Seed = 0,
    out: Annotated[Path, typer.Option(help="Output folder for episode.png, metrics.json.")] =
        Path("runs/demo"),
    config: ConfigFile = None,
    json_out: Json = False,
) -> None:
    """Simulate short transport episodes; print their metrics and plot the first one."""
    from paint_data.eval.demo import run_demo

    if episodes < 1:
        raise ConfigError(f"--episodes must be >= 1, got {episodes}")
    cfg = env_config(terrain=terrain, payload=payload, mass=mass, mass_range=mass_range,
                     profile=profile, episode_seconds=episode_seconds, history=history,
                     seed=seed, num_envs=episodes, config_file=config)
    with _progress() as bar:
        task = bar.add_task(f"{policy}: {episodes} episodes", total=cfg.max_steps)
        result = run_demo(cfg, policy, out, progress=lambda k, n: bar.update(task, completed=k))
    if json_out:
        print(json.dumps({"policy": policy, **result["metrics"]}))
        return
    table = Table(title=f"{policy}, {episodes} episodes of {episode_seconds:g} s "
                        f"({terrain}, {payload}, {profile})")
    table.add_column("metric")
    table.add_column("value", justify="right")
    units = {"lin_tracking_error": "m/s", "ang_tracking_error": "rad/s", "ee_force": "N",
             "ee_torque": "N·m", "intent_alignment": "", "fall_rate": "",
             "payload_tilt_deg": "deg"}
    for name, value in result["metrics"].items():
        table.add_row(name, f"{value:.3f} {units[name]}")
    Console().print(table)
    outcomes = ", ".join(f"{e['mass_kg']:.1f} kg: {e['termination']}" for e in result["episodes"])
    Console().print(f"episodes: {outcomes}")
    Console().print(f"figure: {result['figure']}   metrics: {out / 'metrics.json'}")
    data = result["dataset"]
    Console().print(f"dataset: {data['path']} ({data['episodes']} episodes, {data['frames']} "
                    "frames, LeRobot v3.0 + MCAP; `paint-data inspect` it)")


@app.command()
def envelope(
    masses: Annotated[str, typer.Option(help="Payload masses (kg), comma separated.")] =
        "0,5,10",
    seconds: Annotated[float, typer.Option(help="Seconds each command is held.")] = 8.0,
    terrain: Terrain = "flat",
    out: Annotated[Path | None, typer.Option(help="Write every row as JSON here.")] = None,
    json_out: Json = False,
) -> None:
    """Measure which constant base commands the LL follows without falling."""
    from paint_data.sim.envelope import measure_envelope
    from paint_data.sim.terrain import TerrainConfig

    try:
        mass_list = [float(m) for m in masses.split(",")]
    except ValueError:
        raise ConfigError(f"--masses must be numbers separated by commas, got {masses!r}") from None
    if any(m < 0 for m in mass_list):
        raise ConfigError(f"payload masses must be >= 0 kg, got {masses!r}")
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


def envelope_summary(rows: list[dict], masses: list[float]) -> dict:
    """Per mass: falls overall and inside the default envelope, and the worst tracking there."""
    import numpy as np

    from paint_data.sim.env import EnvConfig
    from paint_data.sim.locomotion import CommandEnvelope

    clip = CommandEnvelope(*EnvConfig().envelope).clip
    summary = {}
    for mass in masses:
        mine = [r for r in rows if r["mass_kg"] == mass]
        commands = np.array([[r["vx"], r["vy"], r["wz"]] for r in mine])
        inside = [r for r, c in zip(mine, commands) if np.allclose(clip(c), c)]
        summary[str(mass)] = {
            "commands": len(mine), "falls": sum(r["fell"] for r in mine),
            "commands_inside": len(inside), "falls_inside": sum(r["fell"] for r in inside),
            "min_speed_ratio_inside": min(r["speed_ratio"] for r in inside if r["speed_ratio"]),
            "min_yaw_ratio_inside": min(r["yaw_ratio"] for r in inside if r["yaw_ratio"]),
            "falling_commands": [[r["vx"], r["vy"], r["wz"]] for r in mine if r["fell"]],
        }
    return summary


@app.command()
def collect(
    out: Annotated[Path, typer.Option(help="Dataset directory (LeRobot v3.0).")],
    policy: PolicyName = "admittance",
    episodes: Annotated[int, typer.Option(help="Episodes the dataset should hold.")] = 16,
    workers: Annotated[int, typer.Option(help="Worker processes (or concurrent Ray tasks).")] = 1,
    seed: Seed = 0,
    backend: Annotated[str, typer.Option(help="local or ray.")] = "local",
    ray_address: Annotated[str | None, typer.Option(
        help="Ray cluster address; default starts a local Ray instance.")] = None,
    resume: Annotated[bool, typer.Option(
        "--resume", help="Complete an interrupted run in --out.")] = False,
    formats: Annotated[str, typer.Option(help="lerobot and/or mcap, comma separated.")] =
        "lerobot,mcap",
    batch_size: Annotated[int, typer.Option(
        help="Episodes simulated side by side per task.")] = 64,
    label_teacher: Annotated[str | None, typer.Option(
        help="Teacher policy file whose action distribution is stored per frame.")] = None,
    terrain: Terrain = "flat",
    payload: Payload = "short",
    mass: Mass = None,
    mass_range: MassRange = None,
    profile: Profile = "ramp-hold-ramp",
    episode_seconds: EpisodeSeconds = 20.0,
    history: History = 8,
    config: ConfigFile = None,
    json_out: Json = False,
) -> None:
    """Record rollouts of a policy as a LeRobot v3.0 dataset (and MCAP logs)."""
    from paint_data.collect.run import CollectConfig
    from paint_data.collect.run import collect as run_collect

    env = env_config(terrain=terrain, payload=payload, mass=mass, mass_range=mass_range,
                     profile=profile, episode_seconds=episode_seconds, history=history,
                     seed=seed, num_envs=1, config_file=config)
    cfg = CollectConfig(out=str(out), policy=policy, episodes=episodes, env=env, seed=seed,
                        workers=workers, backend=backend, ray_address=ray_address,
                        resume=resume, formats=tuple(f for f in formats.split(",") if f),
                        batch_size=batch_size, label_teacher=label_teacher)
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


@app.command("eval")
def eval_command(
    policy: PolicyName = "admittance",
    masses: Annotated[str, typer.Option(help="Payload masses (kg), comma separated.")] =
        "2,4,8",
    episodes: Annotated[int, typer.Option(help="Episodes per mass.")] = 8,
    terrain: Terrain = "flat",
    payload: Payload = "short",
    profile: Profile = "ramp-hold-ramp",
    episode_seconds: EpisodeSeconds = 20.0,
    history: History = 8,
    seed: Seed = 0,
    out: Annotated[Path | None, typer.Option(help="Write metrics.json and metrics.md here.")] =
        None,
    config: ConfigFile = None,
    json_out: Json = False,
) -> None:
    """Closed-loop Table II metrics per payload mass (same episode seeds for every policy)."""
    from paint_data.eval.evaluate import evaluate, markdown_table

    try:
        mass_list = [float(m) for m in masses.split(",")]
    except ValueError:
        raise ConfigError(f"--masses must be numbers separated by commas, got {masses!r}") from None
    base = env_config(terrain=terrain, payload=payload, mass=None, mass_range=None,
                      profile=profile, episode_seconds=episode_seconds, history=history,
                      seed=seed, num_envs=1, config_file=config)
    from paint_data.policies import check_policy_name

    check_policy_name(policy, base)
    with _progress() as bar:
        task = bar.add_task(f"{policy}", total=len(mass_list) * base.max_steps)
        result = evaluate(policy, base, mass_list, episodes, seed, out,
                          progress=lambda k, step, total: bar.update(
                              task, completed=k * total + step))
    if json_out:
        print(json.dumps({"policy": result["policy"], "per_mass": result["per_mass"]}))
        return
    Console().print(markdown_table([result]))
    if out:
        Console().print(f"written: {out / 'metrics.json'}, {out / 'metrics.md'}")


@app.command("train-teacher")
def train_teacher_command(
    out: Annotated[Path, typer.Option(help="Run directory.")],
    iterations: Annotated[int, typer.Option(help="PPO iterations.")] = 1000,
    envs: Annotated[int, typer.Option(help="Environments (a quarter on rough terrain).")] = 64,
    seed: Seed = 0,
    resume: Annotated[bool, typer.Option("--resume", help="Continue from the newest "
                                                         "checkpoint in --out.")] = False,
    history: History = 8,
    json_out: Json = False,
) -> None:
    """Train the privileged teacher with PPO (rsl_rl); export teacher.onnx."""
    from paint_data.models.teacher import TeacherConfig, train_teacher

    config = TeacherConfig(out=str(out), iterations=iterations, envs=envs, seed=seed,
                           resume=resume, history=history)
    command = " ".join(["paint-data", "train-teacher"] + sys.argv[2:])
    summary = train_teacher(config, command=command)
    if json_out:
        print(json.dumps(summary))
        return
    Console().print(f"teacher: {summary['teacher']} ({summary['iterations']} iterations, "
                    f"{summary['env_steps']:,} env steps, {summary['env_steps_per_s']:,.0f} "
                    f"steps/s, {summary['total_seconds'] / 60:.1f} min)")


@app.command()
def inspect(
    path: Annotated[Path, typer.Argument(help="Dataset directory.")],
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


@app.command()
def publish(
    path: Annotated[Path, typer.Argument(help="Dataset directory.")],
    repo_id: Annotated[str, typer.Option(help="Hub dataset id, ORG/NAME.")],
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


@bench_app.command("write")
def bench_write_command(
    episodes: Annotated[int, typer.Option(help="Episodes of 1,000 frames.")] = 8,
    json_out: Json = False,
) -> None:
    """Our episode writer vs lerobot's add_frame/save_episode on the same frames."""
    from paint_data.bench import bench_write

    _print_ratio(bench_write(episodes), json_out, "frames/s written")


@bench_app.command("load")
def bench_load_command(
    history: Annotated[int, typer.Option(help="H, frames per window.")] = 8,
    json_out: Json = False,
) -> None:
    """Our window loader vs LeRobotDataset with delta_timestamps."""
    from paint_data.bench import bench_load

    _print_ratio(bench_load(history), json_out, "windows/s")


@bench_app.command("collect")
def bench_collect_command(
    episodes: Annotated[int, typer.Option(help="Episodes per measurement.")] = 256,
    json_out: Json = False,
) -> None:
    """End-to-end collect frames/s with 1 and 2 workers vs bare physics."""
    from paint_data.bench import bench_collect

    result = bench_collect(episodes)
    if json_out:
        print(json.dumps(result))
        return
    Console().print(f"1 worker {result['per_worker_frames_per_s']:,.0f} frames/s "
                    f"({result['per_worker_ratio']:.2f} of bare physics), 2 workers "
                    f"{result['two_workers_frames_per_s']:,.0f} frames/s "
                    f"({result['two_worker_speedup']:.2f}x)")


def _print_ratio(result: dict, json_out: bool, unit: str) -> None:
    if json_out:
        print(json.dumps(result))
        return
    Console().print(f"ours {result['ours_per_s']:,.0f} {unit}, lerobot "
                    f"{result['lerobot_per_s']:,.0f} {unit}: {result['ratio']:,.0f}x")


@bench_app.command("env")
def bench_env_command(
    seconds: Annotated[float, typer.Option(help="Seconds of timing per measurement.")] = 3.0,
    envs: Annotated[str, typer.Option(help="Batch sizes N, comma separated.")] = "1,64",
    json_out: Json = False,
) -> None:
    """Env control steps/s (physics + LL + admittance) vs bare mj_step, on one core."""
    from paint_data.bench import bench_env

    try:
        sizes = tuple(int(n) for n in envs.split(","))
    except ValueError:
        raise ConfigError(f"--envs must be integers separated by commas, got {envs!r}") from None
    if min(sizes) < 1:
        raise ConfigError(f"--envs must be >= 1, got {envs!r}")
    result = bench_env(sizes, seconds)
    if json_out:
        print(json.dumps(result))
        return
    for n, entry in result["per_n"].items():
        Console().print(f"N={n}: {entry['env_steps_per_s']:.0f} env steps/s, "
                        f"ratio {entry['ratio']:.2f} to bare physics")
    Console().print(f"bare physics: {result['physics_steps_per_s']:.0f} control steps/s "
                    f"({result['mj_step_per_s']:.0f} mj_step/s)")


def main() -> None:
    """Console entry point: run the app, turning user errors into one line and exit 2."""
    try:
        code = app(standalone_mode=False)  # returns typer.Exit's code instead of exiting
        if isinstance(code, int) and code:
            sys.exit(code)
    except PaintDataError as error:
        console.print(f"[red]error:[/red] {error}", highlight=False, soft_wrap=True)
        sys.exit(2)
    except click_exceptions.UsageError as error:
        console.print(f"[red]error:[/red] {error.format_message()}", highlight=False,
                      soft_wrap=True)
        sys.exit(2)
    except typer.Abort:
        console.print("aborted")
        sys.exit(130)
    except typer.Exit as done:
        sys.exit(done.exit_code)
    except KeyboardInterrupt:
        console.print("interrupted: committed episodes are kept; rerun with --resume")
        sys.exit(130)
