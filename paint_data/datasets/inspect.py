"""Summarise and validate a dataset directory, reporting every problem at once."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

__all__ = ["inspect_dataset"]

REQUIRED_INFO = ("codebase_version", "fps", "features", "total_episodes", "total_frames",
                 "data_path", "chunks_size")
MASS_BINS_KG = np.arange(0.0, 11.0, 1.0)


def _read_json(path: Path, problems: list[str]) -> dict | None:
    if not path.exists():
        problems.append(f"missing {path}")
        return None
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        reason = error.msg if hasattr(error, "msg") else error
        problems.append(f"{path} is not valid JSON ({reason})")
        return None


def _check_mcap(path: Path) -> str | None:
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as handle:
            summary = make_reader(handle).get_summary()
        if summary is None or summary.statistics is None:
            return f"{path} has no summary (truncated or unfinished MCAP)"
        return None
    except (McapError, OSError, ValueError, EOFError) as error:
        return f"{path} is not a readable MCAP file ({type(error).__name__}: {error})"


def inspect_dataset(root: str | Path) -> dict:
    """Return counts, features, a mass histogram, termination reasons and ``problems``.

    An empty ``problems`` list means lerobot can load the dataset and every file is whole.
    """
    root = Path(root)
    problems: list[str] = []
    report: dict = {"root": str(root), "problems": problems}
    if not root.is_dir():
        problems.append(f"{root} is not a directory")
        return report
    info = _read_json(root / "meta" / "info.json", problems)
    if info is None:
        return report
    missing_keys = [k for k in REQUIRED_INFO if k not in info]
    if missing_keys:
        problems.append(f"meta/info.json lacks {', '.join(missing_keys)}")
        return report
    if info["codebase_version"] != "v3.0":
        problems.append(f"meta/info.json codebase_version is {info['codebase_version']!r}, "
                        "expected 'v3.0'")
    report.update(episodes=info["total_episodes"], frames=info["total_frames"],
                  fps=info["fps"], features={k: v["shape"] for k, v in info["features"].items()})
    _read_json(root / "meta" / "stats.json", problems)
    if not (root / "meta" / "tasks.parquet").exists():
        problems.append("missing meta/tasks.parquet")

    episodes = []
    for path in sorted((root / "meta" / "episodes").glob("*/*.parquet")):
        try:
            table = pq.read_table(path, columns=[
                "episode_index", "length", "data/chunk_index", "data/file_index",
                "dataset_from_index", "dataset_to_index"] + [
                c for c in pq.read_schema(path).names if c.startswith("paint/")])
            episodes.extend(table.to_pylist())
        except (pa.ArrowInvalid, OSError, KeyError) as error:
            problems.append(f"{path.relative_to(root)} is unreadable ({error})")
    indices = sorted(e["episode_index"] for e in episodes)
    if indices != list(range(info["total_episodes"])):
        present = set(indices)
        gaps = [i for i in range(info["total_episodes"]) if i not in present][:5]
        extra = [i for i in indices if i >= info["total_episodes"]][:5]
        problems.append(f"episodes table does not hold episodes 0..{info['total_episodes'] - 1}"
                        f" exactly (missing {gaps}, beyond info.json {extra}, "
                        f"{len(indices) - len(present)} duplicates)")

    frames_by_file: dict[tuple[int, int], int] = {}
    for path in sorted((root / "data").glob("*/*.parquet")):
        key = (int(path.parent.name.split("-")[1]), int(path.stem.split("-")[1]))
        try:
            metadata = pq.read_metadata(path)
            frames_by_file[key] = metadata.num_rows
            names = set(metadata.schema.to_arrow_schema().names)
            absent = [k for k in info["features"] if k not in names]
            if absent:
                problems.append(f"{path.relative_to(root)} lacks features {absent}")
        except (pa.ArrowInvalid, OSError) as error:
            problems.append(f"{path.relative_to(root)} is corrupt or truncated ({error})")
    for episode in episodes:
        key = (episode["data/chunk_index"], episode["data/file_index"])
        if key not in frames_by_file and not any(
                p.startswith(f"data/chunk-{key[0]:03d}/file-{key[1]:03d}") for p in problems):
            problems.append(f"episode {episode['episode_index']} points to missing "
                            f"data/chunk-{key[0]:03d}/file-{key[1]:03d}.parquet")
        if episode["dataset_to_index"] - episode["dataset_from_index"] != episode["length"]:
            problems.append(f"episode {episode['episode_index']}: index range and length differ")
    if episodes and sum(e["length"] for e in episodes) != info["total_frames"]:
        problems.append(f"episode lengths sum to {sum(e['length'] for e in episodes)}, "
                        f"info.json says {info['total_frames']} frames")
    if frames_by_file and sum(frames_by_file.values()) != info["total_frames"] and not any(
            "corrupt" in p for p in problems):
        problems.append(f"data files hold {sum(frames_by_file.values())} frames, info.json "
                        f"says {info['total_frames']}")

    sidecar = _read_json(root / "meta" / "paint_data.json", []) or {}
    if "mcap" in sidecar.get("formats", []):
        for index in range(info["total_episodes"]):
            path = root / "mcap" / f"episode_{index:06d}.mcap"
            if not path.exists():
                problems.append(f"missing mcap/{path.name}")
            elif (problem := _check_mcap(path)) is not None:
                problems.append(problem.replace(str(root) + "/", ""))

    masses = np.array([e.get("paint/payload_mass_kg", np.nan) for e in episodes], float)
    counts, _ = np.histogram(masses[np.isfinite(masses)], bins=MASS_BINS_KG)
    reasons: dict[str, int] = {}
    for episode in episodes:
        reason = episode.get("paint/termination", "unknown")
        reasons[reason] = reasons.get(reason, 0) + 1
    report.update(mass_histogram={"bins_kg": MASS_BINS_KG.tolist(), "counts": counts.tolist()},
                  terminations=reasons, run={k: sidecar.get(k) for k in (
                      "policy", "seed", "formats", "commit", "simulator")})
    return report
