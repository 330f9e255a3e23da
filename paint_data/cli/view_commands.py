"""Viewing commands: replay (exact state restore), render (MP4 videos), layouts (team
grasp points)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

from rich.console import Console
from rich.table import Table

from paint_data.cli.common import Json, app, parse_list, progress_bar
from paint_data.cli.options import (
    CAMERA,
    DATASET,
    EPISODE_INDEX,
    EPISODE_LIST,
    FRAME_RATE,
    FRAME_SIZE,
    OUTPUT_DIR,
    OUTPUT_FILE,
    argument,
    option,
    parse_size,
)

DatasetDir = Annotated[Path, argument(DATASET, "Dataset collected with --sim-state.")]


@app.command(rich_help_panel="Datasets")
def replay(
    dataset: DatasetDir,
    episode: Annotated[int, option(EPISODE_INDEX, "Episode index.")] = 0,
    json_out: Json = False,
) -> None:
    """Restore every frame of an episode from its recorded simulator state (no simulation)
    and compare the restored state's derived quantities with the recorded features."""
    from paint_data.eval.replay import replay_episode

    result = replay_episode(dataset, episode)
    if json_out:
        print(json.dumps(result))
        return
    table = Table(title=f"episode {result['episode']}: {result['frames']} frames restored")
    table.add_column("feature")
    table.add_column("max |restored - recorded|", justify="right")
    for key, value in result["max_abs_difference"].items():
        table.add_row(key, f"{value:.3g}")
    Console().print(table)


@app.command(rich_help_panel="Datasets")
def render(
    dataset: DatasetDir,
    out: Annotated[Path, option(OUTPUT_DIR, "Output folder for episode_EEEEEE.mp4 and .png.")],
    episodes: Annotated[str, option(EPISODE_LIST, "Episode indices, comma separated.")] = "0",
    fps: Annotated[int, option(FRAME_RATE, "Video frame rate (a divisor of 50).")] = 50,
    size: Annotated[str, option(FRAME_SIZE, "Frame size WIDTHxHEIGHT (pixels).")] = "640x480",
    camera: Annotated[str, option(
        CAMERA, "follow (behind the payload), top (view from above; for teams) or side.")] =
        "follow",
    json_out: Json = False,
) -> None:
    """Render recorded episodes to MP4 (H.264): the partner's force as an arrow, the estimate
    beside it when recorded, time and mass overlaid. Headless: run with MUJOCO_GL=egl."""
    from paint_data.eval.replay import render_episodes

    indices = parse_list(episodes, "--episodes", kind=int, minimum=0)
    height, width = parse_size(size, "--size")
    with progress_bar() as bar:
        task = bar.add_task("render", total=len(indices))

        def update(position: int, done: int, total: int) -> None:
            bar.update(task, completed=position + done / total)

        results = render_episodes(dataset, indices, out, fps=fps, size=(height, width),
                                  camera=camera, progress=update)
    if json_out:
        print(json.dumps(results))
        return
    for r in results:
        Console().print(f"{r['path']}: {r['frames']} frames, {r['duration_s']:.1f} s, "
                        f"{r['bytes'] / 1e3:.0f} kB (still: {r['still']})")


@app.command(rich_help_panel="Datasets")
def layouts(
    out: Annotated[Path, option(OUTPUT_FILE, "Figure file (.png).")] = Path("layouts.png"),
) -> None:
    """Draw every payload preset's grasp layout for every team size it holds (1-8 robots;
    top view: payload, grasp points, robot footprints facing their heading, the leader's
    handle)."""
    from paint_data.eval.plots import plot_layouts

    Console().print(f"written: {plot_layouts(out)}")
