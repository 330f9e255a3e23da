"""Estimator files: a self-contained ONNX graph o_trans -> wrench plus the spec it needs.

The graph takes ``o_trans`` (n, H * frame_dim) float32 — H frames oldest first of the
embodiment's o_trans frame (``arm``: [arm q (6, rad), arm qd (6, rad/s), previous arm command
(6, rad)]), exactly the environment's ``policy`` observation — and returns ``wrench`` (n, 3):
Fx, Fy (N), tau_z (N·m) in the heading frame. Input and output normalisation are baked in. The
metadata entry ``paint_data.estimator_spec`` holds the :class:`EstimatorSpec` as JSON,
including the embodiment contract (files written before it load as ``arm``).

    export_estimator(net, "estimator.onnx", EstimatorSpec(kind="mlp", history=8))
    estimator = load_estimator("estimator.onnx")
    wrench = estimator.predict({"observation.state": windows})     # (n, 3)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from paint_data.datasets.schema import STATE_KEY
from paint_data.errors import ConfigError
from paint_data.formats.onnx_spec import (
    export_with_spec,
    onnx_weights,
    read_spec_entry,
    runtime_session,
)
from paint_data.sim.embodiment import ARM, Embodiment, check_history_fits, get_embodiment

__all__ = ["EstimatorSpec", "export_estimator", "load_estimator", "read_estimator_spec",
           "checked_estimator_spec", "OnnxEstimator", "torch_estimator", "flat_batches",
           "state_windows"]

SPEC_KEY = "paint_data.estimator_spec"


@dataclass
class EstimatorSpec:
    """What an estimator file expects and how it was made.

    Attributes:
        kind: ``mlp`` or ``ridge``.
        history: H, frames of o_trans the graph reads.
        frame_dim: values per frame (the embodiment's; 18 for ``arm``).
        produced_by: the command that made the file.
        dataset: the training dataset (path and episode counts).
        metrics: test-set figures recorded with the file.
        contract: the embodiment contract (:meth:`Embodiment.contract`) the file was made for;
            None in files written before contracts (read as ``arm``).
    """

    kind: str
    history: int
    frame_dim: int = ARM.frame_dim
    produced_by: str = ""
    dataset: dict = field(default_factory=dict)
    metrics: dict = field(default_factory=dict)
    contract: dict | None = field(default_factory=ARM.contract)

    @property
    def embodiment(self) -> Embodiment:
        """The embodiment the file was made for."""
        return get_embodiment((self.contract or ARM.contract())["embodiment"])


def export_estimator(module, path: str | Path, spec: EstimatorSpec) -> Path:
    """Export torch ``module`` (forward(o_trans (n, H * frame_dim)) -> (n, 3)) with ``spec``."""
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
    """The (n, H, frame_dim) o_trans windows of ``{"observation.state": ...}`` (or the array)."""
    return windows[STATE_KEY] if isinstance(windows, dict) else windows


def flat_batches(x, batch_size: int):
    """Consecutive (b, H * frame_dim) float32 batches of (n, H, frame_dim) windows (an array or
    any view indexable by an integer array), in order."""
    for begin in range(0, len(x), batch_size):
        index = np.arange(begin, min(begin + batch_size, len(x)))
        yield np.asarray(x[index], dtype=np.float32).reshape(len(index), -1)


def checked_estimator_spec(path: str | Path, available_history: int,
                           embodiment: Embodiment | None = None) -> EstimatorSpec:
    """``read_estimator_spec``, then ConfigError if its H exceeds ``available_history`` or it
    was made for another embodiment than ``embodiment`` (skipped when None)."""
    spec = read_estimator_spec(path)
    if embodiment is not None and (problems := embodiment.mismatches(spec.contract)):
        raise ConfigError(f"estimator file {path} does not match the environment: "
                          + "; ".join(problems))
    check_history_fits(spec.history, available_history, f"estimator {path}")
    return spec


class OnnxEstimator:
    """An estimator file behind the estimator interface (``predict`` on windows).

    Args:
        path: the ``.onnx`` estimator file.
    """

    input_keys = (STATE_KEY,)

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.spec = read_estimator_spec(self.path)
        self.history, self.kind = self.spec.history, self.spec.kind
        self.embodiment = self.spec.embodiment
        self._session = runtime_session(self.path)

    def fit(self, windows, wrench=None):
        raise ConfigError(f"{self.path} is a trained estimator file; train a new one with "
                          "`paint-data train-estimator`")

    def predict_flat(self, o_trans: np.ndarray) -> np.ndarray:
        """(n, 3) wrench from (n, H * frame_dim) flattened windows (the env's ``policy``
        layout)."""
        o_trans = np.ascontiguousarray(o_trans, dtype=np.float32)
        width = self.history * self.spec.frame_dim
        if o_trans.ndim != 2 or o_trans.shape[1] != width:
            raise ConfigError(f"estimator {self.path.name} reads (n, {width}) o_trans "
                              f"(H={self.history}), got {o_trans.shape}")
        return self._session.run(["wrench"], {"o_trans": o_trans})[0].astype(np.float64)

    def predict_last(self, o_trans: np.ndarray) -> np.ndarray:
        """(n, 3) wrench from the last H frames of (n, >= H * frame_dim) o_trans (an
        environment's ``policy`` observation, which may keep more frames than it reads)."""
        return self.predict_flat(self.embodiment.last_frames(o_trans, self.history))

    def predict(self, windows: dict, batch_size: int = 65536) -> np.ndarray:
        """(n, 3) wrench for ``{"observation.state": (n, H, frame_dim)}`` windows."""
        out = [self.predict_flat(b) for b in flat_batches(state_windows(windows), batch_size)]
        return np.concatenate(out) if out else np.zeros((0, 3))


def load_estimator(path: str | Path) -> OnnxEstimator:
    return OnnxEstimator(path)


def torch_estimator(path: str | Path):
    """The estimator file as a torch ``WrenchNet`` (same weights, differentiable), e.g. to
    embed a frozen estimator in a student policy."""
    import torch  # heavy: only training imports torch, collection and evaluation do not

    from paint_data.networks.mlp import WrenchNet, mlp

    spec = read_estimator_spec(path)
    weights = onnx_weights(path)
    if "body.weight" in weights:
        body = torch.nn.Linear(*weights["body.weight"].shape[::-1])
    else:
        layers = sorted(int(k.split(".")[1]) for k in weights
                        if k.startswith("body.") and k.endswith(".weight"))
        hidden = tuple(weights[f"body.{i}.weight"].shape[0] for i in layers[:-1])
        body = mlp(spec.history * spec.frame_dim, hidden)
    net = WrenchNet(body, weights["in_mean"], weights["in_std"], weights["out_mean"],
                    weights["out_std"], frame_dim=spec.frame_dim)
    net.load_state_dict({k: torch.tensor(np.array(v)) for k, v in weights.items()}, strict=True)
    return net.eval()
