"""Benchmark commands: bench env, write, load, collect."""

from __future__ import annotations

import json
from typing import Annotated

import typer
from rich.console import Console

from paint_data.cli.common import Json, bench_app, parse_list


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

    sizes = tuple(parse_list(envs, "--envs", kind=int, minimum=1))
    result = bench_env(sizes, seconds)
    if json_out:
        print(json.dumps(result))
        return
    for n, entry in result["per_n"].items():
        Console().print(f"N={n}: {entry['env_steps_per_s']:.0f} env steps/s, "
                        f"ratio {entry['ratio']:.2f} to bare physics")
    Console().print(f"bare physics: {result['physics_steps_per_s']:.0f} control steps/s "
                    f"({result['mj_step_per_s']:.0f} mj_step/s)")
