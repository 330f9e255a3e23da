"""Benchmark commands: bench env, write, load, collect, train."""

from __future__ import annotations

import json
from typing import Annotated

from rich.console import Console

from paint_data.cli.common import Json, Robots, bench_app, parse_list
from paint_data.cli.options import CAMERA, COUNT, DURATION, ENVS, ENVS_LIST, HISTORY, option


@bench_app.command("write")
def bench_write_command(
    episodes: Annotated[int, option(COUNT, "Episodes of 1,000 frames.")] = 8,
    json_out: Json = False,
) -> None:
    """Our episode writer vs lerobot's add_frame/save_episode on the same frames."""
    from paint_data.bench import bench_write

    _print_ratio(bench_write(episodes), json_out, "frames/s written")


@bench_app.command("load")
def bench_load_command(
    history: Annotated[int, option(HISTORY, "H, frames per window.")] = 8,
    json_out: Json = False,
) -> None:
    """Our window loader vs LeRobotDataset with delta_timestamps."""
    from paint_data.bench import bench_load

    _print_ratio(bench_load(history), json_out, "windows/s")


@bench_app.command("collect")
def bench_collect_command(
    episodes: Annotated[int, option(COUNT, "Episodes per measurement.")] = 256,
    video: Annotated[str | None, option(
        CAMERA, "Instead: the cost of collect --video CAMERA (one worker, 8 x 4 s episodes, "
                "320x240): frames/s with and without it, rendering frames/s and its share of "
                "collection time.", "--video")] = None,
    json_out: Json = False,
) -> None:
    """End-to-end collect frames/s with 1 and 2 workers vs bare physics."""
    from paint_data.bench import bench_collect, bench_collect_video

    if video is not None:
        result = bench_collect_video(video)
        _print(result, json_out, f"collect {result['plain_frames_per_s']:,.0f} frames/s, with "
               f"--video {result['video_frames_per_s']:,.0f} frames/s; rendering "
               f"{result['render_frames_per_s']:,.0f} frames/s, "
               f"{result['render_share']:.0%} of collection time with --video")
        return
    result = bench_collect(episodes)
    _print(result, json_out, f"1 worker {result['per_worker_frames_per_s']:,.0f} frames/s "
           f"({result['per_worker_ratio']:.2f} of bare physics), 2 workers "
           f"{result['two_workers_frames_per_s']:,.0f} frames/s "
           f"({result['two_worker_speedup']:.2f}x)")


def _print(result: dict, json_out: bool, text: str) -> None:
    """The result as one JSON object on stdout with --json, else the line ``text``."""
    if json_out:
        print(json.dumps(result))
    else:
        Console().print(text)


def _print_ratio(result: dict, json_out: bool, unit: str) -> None:
    _print(result, json_out, f"ours {result['ours_per_s']:,.0f} {unit}, lerobot "
           f"{result['lerobot_per_s']:,.0f} {unit}: {result['ratio']:,.0f}x")


@bench_app.command("env")
def bench_env_command(
    seconds: Annotated[float, option(DURATION, "Seconds of timing per measurement.")] = 3.0,
    envs: Annotated[str, option(ENVS_LIST, "Batch sizes N, comma separated.")] = "1,64",
    threads: Annotated[str | None, option(
        ENVS_LIST, "Instead: env steps/s at the largest N on each of these thread counts "
                   "(e.g. 1,2), alternating, not pinned; speed-ups and a bit-identity check.",
        "--threads")] = None,
    robots: Robots = 1,
    json_out: Json = False,
) -> None:
    """Env control steps/s (physics + LL + admittance) vs bare mj_step, on one core; with
    --robots R, a team's robot-steps/s against bare physics of the same R-robot model."""
    from paint_data.bench import bench_env

    sizes = tuple(parse_list(envs, "--envs", kind=int, minimum=1))
    if threads is not None:
        from paint_data.bench_threads import bench_env_threads

        counts = parse_list(threads, "--threads", kind=int, minimum=1)
        _print_threads(bench_env_threads(counts, max(sizes), seconds), json_out,
                       f"N={max(sizes)}", "env_steps_per_s", "env steps/s")
        return
    result = bench_env(sizes, seconds, robots=robots)
    if json_out:
        print(json.dumps(result))
        return
    for n, entry in result["per_n"].items():
        Console().print(f"N={n}: {entry['env_steps_per_s']:.0f} env steps/s "
                        f"({entry['robot_steps_per_s']:.0f} robot-steps/s), "
                        f"ratio {entry['ratio']:.2f} to bare physics")
    Console().print(f"bare physics: {result['physics_steps_per_s']:.0f} control steps/s "
                    f"({result['mj_step_per_s']:.0f} mj_step/s)")


@bench_app.command("train")
def bench_train_command(
    threads: Annotated[str | None, option(
        ENVS_LIST, "Thread counts, comma separated (default: 1 and every CPU this process "
                   "may use).", "--threads")] = None,
    envs: Annotated[int, option(ENVS, "Environments (a quarter on rough terrain).")] = 64,
    iterations: Annotated[int, option(COUNT, "PPO iterations per timed round.")] = 3,
    json_out: Json = False,
) -> None:
    """PPO iterations/s and env steps/s including updates, 1 thread vs more, in one run."""
    from paint_data.bench_threads import bench_train

    counts = None if threads is None else parse_list(threads, "--threads", kind=int, minimum=1)
    _print_threads(bench_train(counts, envs, iterations), json_out, f"{envs} envs",
                   "env_steps_per_s", "env steps/s incl. updates")


def _print_threads(result: dict, json_out: bool, what: str, key: str, unit: str) -> None:
    if json_out:
        print(json.dumps(result))
        return
    for count, entry in result["per_threads"].items():
        extra = "" if "iterations_per_s" not in entry else (
            f", {entry['iterations_per_s']:.2f} iterations/s, updates "
            f"{entry['update_share']:.0%} of the time")
        Console().print(f"{what}, {count} threads: {entry[key]:,.0f} {unit}{extra}, "
                        f"{result['speedup'][count]:.2f}x")
    Console().print(f"bit-identical across thread counts: {result['identical']} "
                    f"({result['cpus']} CPUs available)")
