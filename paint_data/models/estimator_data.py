"""Estimator inputs and targets from a dataset: history windows, splits by episode, phases.

    data = EstimatorData("data/datasets/teacher_rhr", history=8)
    splits = data.split(val_fraction=0.1, test_fraction=0.1, seed=0)   # frame indices
    x = data.windows(splits["train"])        # lazy (n, H, 18) view, gathered per batch
    y = data.wrench[splits["train"]]          # (n, 3) true Fx, Fy (N), tau_z (N·m)

Splits are by episode (never by frame), so no window of a test episode is ever seen in
training. Windows are gathered from the memory-mapped loader (:class:`HistoryWindows`) on
demand, batch by batch.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paint_data.datasets.loader import HistoryWindows
from paint_data.datasets.writer import DatasetError

__all__ = ["EstimatorData", "WindowView", "phase_masks", "STATE_KEY", "WRENCH_KEY",
           "MASS_KEY", "BASE_POSE_KEY"]

STATE_KEY = "observation.state"
WRENCH_KEY = "observation.privileged.wrench"
MASS_KEY = "observation.privileged.payload_mass"
BASE_POSE_KEY = "observation.base.pose"
HOLD_SETTLE_S = 0.5


class WindowView:
    """A lazy (n, H, D) array of one feature's windows at chosen frames.

    Supports ``len``, ``shape`` and integer-array indexing (``view[idx]`` gathers those
    windows as float32), which is all estimators' ``fit`` / ``predict`` need.
    """

    def __init__(self, source: HistoryWindows, key: str, frames: np.ndarray):
        self.source, self.key, self.frames = source, key, np.asarray(frames, dtype=np.int64)
        width = source.columns[key].shape[1]
        self.shape = (len(self.frames), source.history, width)

    def __len__(self) -> int:
        return len(self.frames)

    def __getitem__(self, index) -> np.ndarray:
        frames = self.frames[index]
        rows, _ = self.source.indices(np.atleast_1d(frames))
        return np.asarray(self.source.columns[self.key][rows], dtype=np.float32)

    def __array__(self, dtype=None, copy=None):
        out = self[np.arange(len(self))]
        return out if dtype is None else out.astype(dtype)


def phase_masks(wrench: np.ndarray, episode_index: np.ndarray, dt: float,
                settle_s: float = HOLD_SETTLE_S) -> dict[str, np.ndarray]:
    """Per-frame ``hold`` (intent constant and non-zero for >= settle_s) and ``ramp`` (intent
    changing at this frame) masks of (N, 3) wrenches in episode order."""
    n = len(wrench)
    start = np.r_[True, episode_index[1:] != episode_index[:-1]]
    changing = np.zeros(n, bool)
    changing[1:] = np.any(np.abs(np.diff(wrench, axis=0)) > 1e-6, axis=1)
    changing &= ~start
    frames = np.arange(n)
    last_change = np.maximum.accumulate(np.where(changing | start, frames, 0))
    settled = (frames - last_change) * dt >= settle_s
    nonzero = np.any(np.abs(wrench) > 1e-6, axis=1)
    return {"hold": settled & nonzero & ~changing, "ramp": changing}


class EstimatorData:
    """Everything estimator training and evaluation read from one dataset.

    Args:
        root: dataset directory (LeRobot v3.0, written by ``paint-data collect``).
        history: H, frames per window (>= 1, at most the shortest episode).
        extra_keys: further features to window (the analytic estimator's base pose).

    Attributes:
        wrench: (N, 3) true intent per frame; ``mass_kg`` (N,); ``episode_index`` (N,);
        ``phases``: {"hold", "ramp"} -> (N,) bool.
    """

    def __init__(self, root: str | Path, history: int, extra_keys: tuple[str, ...] = ()):
        root = Path(root)
        if not (root / "meta" / "info.json").exists():
            raise DatasetError(f"dataset {root} does not exist (no meta/info.json); collect one "
                               "with `paint-data collect --out DIR`")
        keys = [STATE_KEY, WRENCH_KEY, MASS_KEY, *extra_keys]
        self.source = HistoryWindows(root, history, keys)
        self.root, self.history = root, history
        self.wrench = np.asarray(self.source.column(WRENCH_KEY), dtype=np.float64)
        self.mass_kg = np.asarray(self.source.column(MASS_KEY)[:, 0], dtype=np.float64)
        self.episode_index = self.source.episode_index
        self.dt = 1.0 / _fps(root)
        self.phases = phase_masks(self.wrench, self.episode_index, self.dt)

    def __len__(self) -> int:
        return self.source.n_frames

    @property
    def episodes(self) -> np.ndarray:
        return np.unique(self.episode_index)

    def split(self, val_fraction: float = 0.1, test_fraction: float = 0.1,
              seed: int = 0) -> dict[str, np.ndarray]:
        """Frame indices of ``train`` / ``val`` / ``test``, split by episode at random."""
        if val_fraction < 0 or test_fraction < 0 or val_fraction + test_fraction >= 1:
            raise DatasetError(f"split fractions must be >= 0 and sum below 1, got val "
                               f"{val_fraction}, test {test_fraction}")
        episodes = np.random.default_rng(seed).permutation(self.episodes)
        n_test = max(1, round(test_fraction * len(episodes))) if test_fraction else 0
        n_val = max(1, round(val_fraction * len(episodes))) if val_fraction else 0
        if n_test + n_val >= len(episodes):
            raise DatasetError(f"{self.root} has {len(episodes)} episodes: too few to split "
                               f"into train, validation ({n_val}) and test ({n_test})")
        groups = {"test": episodes[:n_test], "val": episodes[n_test:n_test + n_val],
                  "train": episodes[n_test + n_val:]}
        return {name: np.flatnonzero(np.isin(self.episode_index, eps))
                for name, eps in groups.items()}

    def windows(self, frames: np.ndarray, key: str = STATE_KEY) -> WindowView:
        return WindowView(self.source, key, frames)

    def inputs(self, frames: np.ndarray, keys: tuple[str, ...]) -> dict[str, WindowView]:
        """``{key: WindowView}`` for an estimator's ``input_keys``."""
        return {key: self.windows(frames, key) for key in keys}


def _fps(root: Path) -> float:
    import json

    return float(json.loads((root / "meta" / "info.json").read_text())["fps"])
