"""Fast history windows from a paint-data (LeRobot v3.0) dataset, for training.

The data files are converted once into an uncompressed Arrow IPC file under
``DIR/.paint_cache/`` and memory-mapped from there, so columns are zero-copy numpy views.
Windows follow lerobot's ``delta_timestamps`` semantics exactly: the window of frame t over
H steps holds frames t-H+1 .. t of the same episode; indices before the episode start are
clamped to its first frame and flagged in ``{key}_is_pad``.

    windows = HistoryWindows("data/datasets/run1", history=8,
                             keys=["observation.state", "observation.privileged.wrench"])
    x = windows.window("observation.state")            # (N, 8, 18) for every frame
    batch = windows.batch(np.arange(256))               # dict of (256, H, D) + *_is_pad
    dataset = windows.torch_dataset()                   # torch.utils.data.Dataset
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from paint_data.datasets.schema import robot_columns
from paint_data.datasets.writer import DatasetError
from paint_data.errors import ConfigError
from paint_data.sim.embodiment import check_history_length, embodiment_of_robot_type

__all__ = ["HistoryWindows", "load_frames", "episode_frames", "episode_metadata",
           "dataset_embodiment"]

CACHE_DIR = ".paint_cache"


def _cache_path(root: Path, info: dict) -> Path:
    tag = f"{info['total_episodes']}-{info['total_frames']}"
    return root / CACHE_DIR / f"frames-{tag}.arrow"


def load_frames(root: str | Path) -> pa.Table:
    """Every frame of the dataset as one memory-mapped Arrow table (built on first use)."""
    root = Path(root)
    info_path = root / "meta" / "info.json"
    if not info_path.exists():
        raise DatasetError(f"{root} is not a dataset: {info_path} does not exist")
    info = json.loads(info_path.read_text())
    cache = _cache_path(root, info)
    if not cache.exists():
        paths = sorted((root / "data").glob("*/*.parquet"))
        if not paths:
            raise DatasetError(f"{root} has no data files under data/")
        tables = []
        for path in paths:
            try:
                tables.append(pq.read_table(path, memory_map=True))
            except (pa.ArrowInvalid, OSError) as error:
                raise DatasetError(f"cannot read {path}: {error}") from None
        table = pa.concat_tables(tables).combine_chunks()
        if table.num_rows != info["total_frames"]:
            raise DatasetError(f"{root}: data files hold {table.num_rows} frames, info.json "
                               f"says {info['total_frames']}; run `paint-data inspect {root}`")
        cache.parent.mkdir(exist_ok=True)
        for stale in cache.parent.glob("frames-*.arrow"):
            stale.unlink()
        tmp = cache.with_suffix(".tmp")
        with pa.OSFile(str(tmp), "wb") as sink, pa.ipc.new_file(sink, table.schema) as writer:
            writer.write_table(table)
        tmp.replace(cache)
    return pa.ipc.open_file(pa.memory_map(str(cache))).read_all()


def _column(table: pa.Table, key: str) -> np.ndarray:
    column = table.column(key).combine_chunks()
    if pa.types.is_fixed_size_list(column.type):
        width = column.type.list_size
        return column.flatten().to_numpy(zero_copy_only=False).reshape(-1, width)
    return column.to_numpy(zero_copy_only=False).reshape(-1, 1)


def episode_metadata(root: str | Path) -> list[dict]:
    """Per-episode rows of ``meta/episodes`` (``episode_index``, ``length``, the ``paint/*``
    columns), in episode order."""
    rows = []
    for path in sorted((Path(root) / "meta" / "episodes").glob("*/*.parquet")):
        try:
            names = pq.read_schema(path).names
            rows.extend(pq.read_table(path, columns=["episode_index", "length"] + [
                c for c in names if c.startswith("paint/")]).to_pylist())
        except (pa.ArrowInvalid, OSError, KeyError) as error:
            raise DatasetError(f"cannot read {path}: {error}") from None
    return sorted(rows, key=lambda row: row["episode_index"])


def episode_frames(root: str | Path, keys: list[str], optional: list[str] = (),
                   episodes=None) -> tuple[list[dict[str, np.ndarray]], list[dict]]:
    """The frames of whole episodes: per episode ``{key: (T, D)}`` ((T,) for width 1) and its
    metadata row (:func:`episode_metadata`).

    Args:
        root: dataset directory.
        keys: features every episode must have (DatasetError naming the first missing one).
        optional: features read when the dataset has them.
        episodes: episode indices to read (None: all).
    """
    table = load_frames(root)
    missing = [k for k in keys if k not in table.column_names]
    if missing:
        raise DatasetError(f"{root} has no feature {missing[0]!r}; it has "
                           f"{', '.join(table.column_names)}")
    keys = list(keys) + [k for k in optional if k in table.column_names]
    columns = {k: _column(table, k) for k in keys}
    index = _column(table, "episode_index")[:, 0]
    meta = {row["episode_index"]: row for row in episode_metadata(root)}
    wanted = sorted(meta) if episodes is None else [int(e) for e in episodes]
    unknown = [e for e in wanted if e not in meta]
    if unknown:
        raise DatasetError(f"{root} has no episode {unknown[0]} (it has {len(meta)})")
    starts = np.searchsorted(index, wanted, side="left")
    ends = np.searchsorted(index, wanted, side="right")
    frames = [{k: (v[a:b, 0] if v.shape[1] == 1 else v[a:b]) for k, v in columns.items()}
              for a, b in zip(starts, ends)]
    return frames, [meta[e] for e in wanted]


class HistoryWindows:
    """(N, H, D) history windows of chosen features over every frame of a dataset.

    Args:
        root: dataset directory.
        history: H >= 1, frames per window (the current frame last).
        keys: feature names to window; others can be read with :meth:`column`.
        robot: in a team dataset (``collect --robots R``), read robot ``robot``'s columns of
            every per-robot feature (the single-robot layout); 0 when None.
    """

    def __init__(self, root: str | Path, history: int, keys: list[str],
                 robot: int | None = None):
        check_history_length(history)
        self.root, self.history, self.keys = Path(root), history, list(keys)
        self.table = load_frames(self.root)
        missing = [k for k in self.keys if k not in self.table.column_names]
        if missing:
            raise DatasetError(f"{self.root} has no feature {missing[0]!r}; it has "
                               f"{', '.join(self.table.column_names)}")
        meta = episode_metadata(self.root)
        self.robots = int(meta[0].get("paint/robots", 1) or 1) if meta else 1
        self.robot = 0 if robot is None else int(robot)
        if not 0 <= self.robot < self.robots:
            raise DatasetError(f"{self.root} holds robots 0 to {self.robots - 1}, not "
                               f"robot {self.robot}")
        self.columns = {k: self._robot_view(k, _column(self.table, k)) for k in self.keys}
        episode = _column(self.table, "episode_index")[:, 0]
        self.episode_index = episode
        starts = np.flatnonzero(np.r_[True, episode[1:] != episode[:-1]])
        lengths = np.diff(np.r_[starts, len(episode)])
        self.episode_start = np.repeat(starts, lengths)  # (N,) first frame of each frame's ep
        self.n_frames = len(episode)
        if lengths.size and lengths.min() < history:
            short = int(np.argmin(lengths))
            raise DatasetError(f"history H={history} is longer than episode "
                               f"{int(episode[starts[short]])} ({int(lengths[short])} frames)")

    def __len__(self) -> int:
        return self.n_frames

    def _robot_view(self, key: str, values: np.ndarray) -> np.ndarray:
        if self.robots == 1:
            return values
        return values[:, robot_columns(key, values.shape[1], self.robot, self.robots)]

    def column(self, key: str) -> np.ndarray:
        """(N, D) values of any feature (this robot's columns), zero-copy where possible."""
        if key in self.columns:
            return self.columns[key]
        return self._robot_view(key, _column(self.table, key))

    def indices(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n, H) frame indices of the windows ending at ``frames`` and their pad mask."""
        frames = np.asarray(frames, dtype=np.int64)
        offsets = np.arange(-self.history + 1, 1, dtype=np.int64)
        raw = frames[:, None] + offsets
        start = self.episode_start[frames][:, None]
        return np.maximum(raw, start), raw < start

    def batch(self, frames: np.ndarray) -> dict[str, np.ndarray]:
        """Windows ending at ``frames``: ``{key: (n, H, D), key + "_is_pad": (n, H)}``."""
        index, pad = self.indices(frames)
        out = {}
        for key, values in self.columns.items():
            out[key] = values[index]
            out[f"{key}_is_pad"] = pad
        return out

    def window(self, key: str) -> np.ndarray:
        """(N, H, D) windows of ``key`` ending at every frame."""
        index, _ = self.indices(np.arange(self.n_frames))
        return self.columns[key][index]

    def torch_dataset(self):
        """A ``torch.utils.data.Dataset`` whose item i is :meth:`batch` of frame i."""
        import torch
        from torch.utils.data import Dataset

        windows = self

        class _Windows(Dataset):
            def __len__(self):
                return windows.n_frames

            def __getitem__(self, i):
                item = windows.batch(np.array([i]))
                return {k: torch.from_numpy(np.ascontiguousarray(v[0])) for k, v in
                        item.items()}

        return _Windows()


def dataset_embodiment(roots) -> str:
    """The embodiment the datasets ``roots`` were recorded with (their ``robot_type``);
    ConfigError if they differ."""
    names = {}
    for root in roots:
        info = json.loads((Path(root) / "meta" / "info.json").read_text())
        names[str(root)] = embodiment_of_robot_type(info.get("robot_type")).name
    if len(set(names.values())) > 1:
        raise ConfigError("the datasets were recorded with different embodiments ("
                          + ", ".join(f"{r}: {n}" for r, n in names.items())
                          + "); train one model per embodiment")
    return next(iter(names.values()))
