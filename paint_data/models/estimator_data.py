"""Estimator inputs and targets from a dataset: history windows, splits by episode, phases.

    data = EstimatorData("data/datasets/teacher_rhr", history=8)     # or a list of datasets
    splits = data.split(val_fraction=0.1, test_fraction=0.1, seed=0)   # frame indices
    x = data.windows(splits["train"])        # lazy (n, H, 18) view, gathered per batch
    y = data.wrench[splits["train"]]          # (n, 3) true Fx, Fy (N), tau_z (N·m)

Splits are by episode (never by frame), so no window of a test episode is ever seen in
training. Windows are gathered from the memory-mapped loader (:class:`HistoryWindows`) on
demand, batch by batch. Several datasets (e.g. DAgger rounds collected with the estimator in
the loop) are read as one: frames are numbered through them in order, and episode ids are
made unique by dataset.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paint_data.datasets.loader import HistoryWindows
from paint_data.datasets.schema import (
    BASE_POSE_KEY,
    EE_WRENCH_KEY,
    MASS_KEY,
    STATE_KEY,
    WRENCH_KEY,
)
from paint_data.datasets.writer import DatasetError
from paint_data.errors import ConfigError
from paint_data.sim.kinematics import received_from_grasp
from paint_data.sim.math3d import yaw_of
from paint_data.task import HOLD_SETTLE_S, hold_mask

__all__ = ["EstimatorData", "WindowView", "phase_masks", "TARGETS", "check_target", "STATE_KEY",
           "WRENCH_KEY",
           "MASS_KEY", "BASE_POSE_KEY"]

TARGETS = ("intent", "received")
"""What an estimator learns to read: ``intent``, the dataset's privileged ``wrench`` (one
robot: the partner's intent at the grasp; a team robot: the wrench through its own grasp), or
``received``, the wrench through the robot's own grasp for every dataset (Fx, Fy in the
heading frame, tau_z about the grip; from ``observation.ee.wrench`` and the base heading), the
quantity a team robot's ``wrench`` holds: one robot's grasp also carries the payload's own
dynamics between the partner's push and the gripper."""


def check_target(target: str, name: str) -> str:
    """``target`` if it is one of :data:`TARGETS`, else ConfigError naming ``name``."""
    if target not in TARGETS:
        raise ConfigError(f"unknown {name} {target!r}; choose {' or '.join(TARGETS)}")
    return target



class WindowView:
    """A lazy (n, H, D) array of one feature's windows at chosen frames of several sources.

    Supports ``len``, ``shape`` and integer-array indexing (``view[idx]`` gathers those
    windows as float32), which is all estimators' ``fit`` / ``predict`` need.

    Args:
        sources: the datasets' window readers, frames numbered through them in order.
        key: the feature.
        frames: global frame numbers of the view's rows.
    """

    def __init__(self, sources: list[HistoryWindows], key: str, frames: np.ndarray):
        self.sources, self.key = sources, key
        self.frames = np.asarray(frames, dtype=np.int64)
        self.offsets = np.cumsum([0] + [s.n_frames for s in sources])
        width = sources[0].columns[key].shape[1]
        self.shape = (len(self.frames), sources[0].history, width)

    def __len__(self) -> int:
        return len(self.frames)

    def __getitem__(self, index) -> np.ndarray:
        frames = np.atleast_1d(self.frames[index])
        out = np.empty((len(frames), *self.shape[1:]), dtype=np.float32)
        which = np.searchsorted(self.offsets, frames, side="right") - 1
        for k in np.unique(which):
            rows = which == k
            local, _ = self.sources[k].indices(frames[rows] - self.offsets[k])
            out[rows] = self.sources[k].columns[self.key][local]
        return out

    def __array__(self, dtype=None, copy=None):
        out = self[np.arange(len(self))]
        return out if dtype is None else out.astype(dtype)


def phase_masks(wrench: np.ndarray, episode_index: np.ndarray, dt: float,
                settle_s: float = HOLD_SETTLE_S) -> dict[str, np.ndarray]:
    """Per-frame ``hold`` (:func:`paint_data.task.hold_mask`) and ``ramp`` (intent changing at
    this frame) masks of (N, 3) wrenches of consecutive episodes."""
    start = np.r_[True, episode_index[1:] != episode_index[:-1]]
    changing = np.zeros(len(wrench), bool)
    changing[1:] = np.any(np.abs(np.diff(wrench, axis=0)) > 1e-6, axis=1)
    changing &= ~start
    return {"hold": hold_mask(wrench, dt, settle_s, episode_start=start), "ramp": changing}


class EstimatorData:
    """Everything estimator training and evaluation read from one dataset.

    Args:
        root: dataset directory (LeRobot v3.0, written by ``paint-data collect``), or a list
            of them read as one.
        history: H, frames per window (>= 1, at most the shortest episode).
        extra_keys: further features to window (the analytic estimator's base pose).
        robot: in team datasets, the robot whose view to read (its o_trans and the wrench it
            received), or ``"all"`` to pool every robot's view (each robot's episodes kept
            apart as episodes of their own); None reads robot 0 (the only one elsewhere).
        target: ``intent`` or ``received`` (:data:`TARGETS`): what ``wrench`` holds.

    Attributes:
        wrench: (N, 3) the target per frame, Fx, Fy (N), tau_z (N·m); ``mass_kg`` (N,);
        ``episode_index`` (N,);
        ``phases``: {"hold", "ramp"} -> (N,) bool.
    """

    def __init__(self, root: str | Path | list, history: int,
                 extra_keys: tuple[str, ...] = (), robot: int | str | None = None,
                 target: str = "intent"):
        roots = [Path(r) for r in (root if isinstance(root, list | tuple) else [root])]
        if not roots:
            raise DatasetError("no dataset given")
        check_target(target, "estimator target")
        for path in roots:
            if not (path / "meta" / "info.json").exists():
                raise DatasetError(f"dataset {path} does not exist (no meta/info.json); collect "
                                   "one with `paint-data collect --out DIR`")
        grasp_keys = (EE_WRENCH_KEY, BASE_POSE_KEY) if target == "received" else ()
        keys = list(dict.fromkeys([STATE_KEY, WRENCH_KEY, MASS_KEY, *extra_keys, *grasp_keys]))
        if robot == "all":
            self.sources = []
            for path in roots:
                first = HistoryWindows(path, history, keys)
                self.sources += [first] + [HistoryWindows(path, history, keys, robot=k)
                                           for k in range(1, first.robots)]
        else:
            self.sources = [HistoryWindows(path, history, keys, robot=robot) for path in roots]
        self.roots, self.history = roots, history
        self.root = roots[0] if len(roots) == 1 else Path("+".join(str(r) for r in roots))
        self.target = target
        self.wrench = np.concatenate([_target(s, target) for s in self.sources])
        self.mass_kg = np.concatenate([np.asarray(s.column(MASS_KEY)[:, 0], dtype=np.float64)
                                       for s in self.sources])
        stride = 1 + max(int(s.episode_index.max(initial=0)) for s in self.sources)
        self.episode_index = np.concatenate([k * stride + s.episode_index
                                             for k, s in enumerate(self.sources)])
        rates = {_fps(source.root) for source in self.sources}
        if len(rates) > 1:
            raise DatasetError(f"datasets differ in frame rate: {sorted(rates)} fps")
        self.dt = 1.0 / rates.pop()
        self.phases = phase_masks(self.wrench, self.episode_index, self.dt)

    def __len__(self) -> int:
        return len(self.wrench)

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
        return WindowView(self.sources, key, frames)

    def inputs(self, frames: np.ndarray, keys: tuple[str, ...]) -> dict[str, WindowView]:
        """``{key: WindowView}`` for an estimator's ``input_keys``."""
        return {key: self.windows(frames, key) for key in keys}


def _target(source: HistoryWindows, target: str) -> np.ndarray:
    if target == "intent":
        return np.asarray(source.column(WRENCH_KEY), dtype=np.float64)
    pose = np.asarray(source.column(BASE_POSE_KEY), dtype=np.float64)
    return received_from_grasp(np.asarray(source.column(EE_WRENCH_KEY))[:, :6],
                               yaw_of(pose[:, 3:7]))


def _fps(root: Path) -> float:
    import json

    return float(json.loads((root / "meta" / "info.json").read_text())["fps"])
