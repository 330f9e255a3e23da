"""Estimator files: a self-contained ONNX graph o_trans -> wrench plus the spec it needs.

The graph takes ``o_trans`` (n, H*18) float32 — H frames oldest first, each [arm q (6, rad),
arm qd (6, rad/s), previous arm command (6, rad)], exactly the environment's ``policy``
observation — and returns ``wrench`` (n, 3): Fx, Fy (N), tau_z (N·m) in the heading frame.
Input and output normalisation are baked in. The metadata entry ``paint_data.estimator_spec``
holds the :class:`EstimatorSpec` as JSON.

    export_estimator(net, "estimator.onnx", EstimatorSpec(kind="mlp", history=8))
    estimator = load_estimator("estimator.onnx")
    wrench = estimator.predict({"observation.state": windows})     # (n, 3)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from paint_data.errors import ConfigError
from paint_data.onnx_files import export_with_spec, read_spec_entry
from paint_data.sim.env import FRAME_DIM

__all__ = ["EstimatorSpec", "export_estimator", "load_estimator", "read_estimator_spec",
           "checked_estimator_spec", "check_history", "OnnxEstimator", "torch_estimator",
           "flat_batches", "state_windows"]

SPEC_KEY = "paint_data.estimator_spec"
STATE_KEY = "observation.state"  # o_trans frames, the input of every estimator
BASE_POSE_KEY = "observation.base.pose"  # the analytic estimator's base motion


@dataclass
class EstimatorSpec:
    """What an estimator file expects and how it was made.

    Attributes:
        kind: ``mlp`` or ``ridge``.
        history: H, frames of o_trans the graph reads.
        frame_dim: values per frame (18).
        produced_by: the command that made the file.
        dataset: the training dataset (path and episode counts).
        metrics: test-set figures recorded with the file.
    """

    kind: str
    history: int
    frame_dim: int = FRAME_DIM
    produced_by: str = ""
    dataset: dict = field(default_factory=dict)
    metrics: dict = field(default_factory=dict)


def export_estimator(module, path: str | Path, spec: EstimatorSpec) -> Path:
    """Export torch ``module`` (forward(o_trans (n, H*18)) -> (n, 3)) with ``spec``."""
    import torch

    example = (torch.zeros(1, spec.history * spec.frame_dim),)
    return export_with_spec(module, path, example, ["o_trans"], ["wrench"], SPEC_KEY,
                            asdict(spec))


def read_estimator_spec(path: str | Path) -> EstimatorSpec:
    """The spec stored in estimator file ``path``; ConfigError if it is not one."""
    return EstimatorSpec(**read_spec_entry(
        path, SPEC_KEY, "estimator file",
        "; train one with `paint-data train-estimator`"))


def state_windows(windows):
    """The (n, H, 18) o_trans windows of ``{"observation.state": ...}`` (or the array)."""
    return windows[STATE_KEY] if isinstance(windows, dict) else windows


def flat_batches(x, batch_size: int):
    """Consecutive (b, H*18) float32 batches of (n, H, 18) windows (an array or any view
    indexable by an integer array), in order."""
    for begin in range(0, len(x), batch_size):
        index = np.arange(begin, min(begin + batch_size, len(x)))
        yield np.asarray(x[index], dtype=np.float32).reshape(len(index), -1)


def check_history(estimator_history: int, available: int, path) -> None:
    """ConfigError unless an estimator reading ``estimator_history`` frames fits in the
    ``available`` frames of o_trans."""
    if estimator_history > available:
        raise ConfigError(f"estimator {path} reads H={estimator_history} frames, more than the "
                          f"H={available} available; pass --history {estimator_history} or more")


def checked_estimator_spec(path: str | Path, available_history: int) -> EstimatorSpec:
    """``read_estimator_spec``, then ConfigError if its H exceeds ``available_history``."""
    spec = read_estimator_spec(path)
    check_history(spec.history, available_history, path)
    return spec


class OnnxEstimator:
    """An estimator file behind the estimator interface (``predict`` on windows).

    Args:
        path: the ``.onnx`` estimator file.
    """

    input_keys = (STATE_KEY,)

    def __init__(self, path: str | Path):
        import onnxruntime as ort

        self.path = Path(path)
        self.spec = read_estimator_spec(self.path)
        self.history, self.kind = self.spec.history, self.spec.kind
        options = ort.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        self._session = ort.InferenceSession(str(self.path), options,
                                             providers=["CPUExecutionProvider"])

    def fit(self, windows, wrench=None):
        raise ConfigError(f"{self.path} is a trained estimator file; train a new one with "
                          "`paint-data train-estimator`")

    def predict_flat(self, o_trans: np.ndarray) -> np.ndarray:
        """(n, 3) wrench from (n, H*18) flattened windows (the env's ``policy`` layout)."""
        o_trans = np.ascontiguousarray(o_trans, dtype=np.float32)
        width = self.history * self.spec.frame_dim
        if o_trans.ndim != 2 or o_trans.shape[1] != width:
            raise ConfigError(f"estimator {self.path.name} reads (n, {width}) o_trans "
                              f"(H={self.history}), got {o_trans.shape}")
        return self._session.run(["wrench"], {"o_trans": o_trans})[0].astype(np.float64)

    def predict_last(self, o_trans: np.ndarray) -> np.ndarray:
        """(n, 3) wrench from the last H frames of (n, >= H*18) o_trans (an environment's
        ``policy`` observation, which may keep more frames than the estimator reads)."""
        return self.predict_flat(o_trans[:, -self.history * self.spec.frame_dim:])

    def predict(self, windows: dict, batch_size: int = 65536) -> np.ndarray:
        """(n, 3) wrench for ``{"observation.state": (n, H, 18)}`` windows."""
        out = [self.predict_flat(b) for b in flat_batches(state_windows(windows), batch_size)]
        return np.concatenate(out) if out else np.zeros((0, 3))


def load_estimator(path: str | Path) -> OnnxEstimator:
    return OnnxEstimator(path)


def torch_estimator(path: str | Path):
    """The estimator file as a torch ``WrenchNet`` (same weights, differentiable), e.g. to
    embed a frozen estimator in a student policy."""
    import onnx
    import torch
    from onnx import numpy_helper

    from paint_data.models.mlp_estimator import WrenchNet, mlp

    spec = read_estimator_spec(path)
    weights = {i.name: numpy_helper.to_array(i) for i in onnx.load(str(path)).graph.initializer}
    if "body.weight" in weights:
        body = torch.nn.Linear(*weights["body.weight"].shape[::-1])
    else:
        layers = sorted(int(k.split(".")[1]) for k in weights
                        if k.startswith("body.") and k.endswith(".weight"))
        hidden = tuple(weights[f"body.{i}.weight"].shape[0] for i in layers[:-1])
        body = mlp(spec.history * spec.frame_dim, hidden)
    net = WrenchNet(body, weights["in_mean"], weights["in_std"], weights["out_mean"],
                    weights["out_std"])
    net.load_state_dict({k: torch.tensor(np.array(v)) for k, v in weights.items()}, strict=True)
    return net.eval()
