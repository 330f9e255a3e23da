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

__all__ = ["EstimatorSpec", "export_estimator", "load_estimator", "read_estimator_spec",
           "OnnxEstimator", "torch_estimator"]

SPEC_KEY = "paint_data.estimator_spec"
STATE_KEY = "observation.state"
FRAME_DIM = 18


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

    def predict(self, windows: dict, batch_size: int = 65536) -> np.ndarray:
        """(n, 3) wrench for ``{"observation.state": (n, H, 18)}`` windows."""
        state = windows[STATE_KEY]
        out = []
        for start in range(0, len(state), batch_size):
            chunk = np.asarray(state[np.arange(start, min(start + batch_size, len(state)))])
            out.append(self.predict_flat(chunk.reshape(len(chunk), -1)))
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
