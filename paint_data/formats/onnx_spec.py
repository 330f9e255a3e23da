"""ONNX files carrying a JSON spec in their metadata (policy and estimator files share this)."""

from __future__ import annotations

import io
import json
import warnings
from pathlib import Path

from paint_data.errors import ConfigError

__all__ = ["export_with_spec", "read_spec_entry", "runtime_session", "onnx_weights"]


def export_with_spec(module, path: str | Path, example: tuple, input_names: list[str],
                     output_names: list[str], spec_key: str, spec: dict) -> Path:
    """Export torch ``module`` (batch-first, dynamic batch) to ``path`` with ``spec`` as JSON
    under the metadata key ``spec_key``."""
    import onnx
    import torch

    path = Path(path)
    axes = {name: {0: "batch"} for name in input_names + output_names}
    buffer = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(module.eval(), example, buffer, input_names=input_names,
                          output_names=output_names, dynamic_axes=axes, dynamo=False)
    model = onnx.load_from_string(buffer.getvalue())
    entry = model.metadata_props.add()
    entry.key, entry.value = spec_key, json.dumps(spec)
    path.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(model, str(path))
    return path


def onnx_weights(path: str | Path) -> dict:
    """The initialisers (weights and constants) of ONNX file ``path`` as numpy arrays, by name."""
    import numpy as np
    import onnx
    from onnx import numpy_helper

    graph = onnx.load(str(path)).graph
    return {i.name: np.array(numpy_helper.to_array(i)) for i in graph.initializer}


def read_spec_entry(path: str | Path, spec_key: str, what: str, missing_hint: str = "") -> dict:
    """The JSON spec under ``spec_key`` of ONNX file ``path``; ConfigError naming the file
    (as a ``what``, e.g. "policy file") if it is missing, not ONNX, or has no spec."""
    import onnx

    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{what} {path} does not exist{missing_hint}")
    try:
        model = onnx.load(str(path), load_external_data=False)
    except Exception as error:  # noqa: BLE001 - onnx raises several types for bad files
        raise ConfigError(f"{path} is not an ONNX {what} ({type(error).__name__})") from None
    entries = {p.key: p.value for p in model.metadata_props}
    if spec_key not in entries:
        raise ConfigError(f"{path} has no {spec_key} metadata: not a paint-data {what}")
    return json.loads(entries[spec_key])


def runtime_session(path: str | Path, threads: int = 1):
    """An onnxruntime CPU session of ``path`` using ``threads`` intra-op threads."""
    import onnxruntime as ort

    from paint_data.threads import onnx_session_options

    return ort.InferenceSession(str(path), onnx_session_options(threads),
                                providers=["CPUExecutionProvider"])
