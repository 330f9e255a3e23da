"""Estimator commands: train-estimator."""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

from paint_data.cli.common import Json, app, console


@app.command("train-estimator", rich_help_panel="Simulate, train, evaluate")
def train_estimator_command(
    dataset: Annotated[Path, typer.Option(help="Training dataset (from `collect`).")],
    out: Annotated[Path, typer.Option(help="Run directory: estimator.onnx, metrics.json, "
                                           "summary.md, loss.png.")],
    history: Annotated[int | None, typer.Option(
        help="H, frames of o_trans per window [default: 8].")] = None,
    kind: Annotated[str | None, typer.Option(
        help="mlp (the paper's estimator), ridge, or analytic (Eq. 3-4, no training) "
             "[default: mlp].")] = None,
    epochs: Annotated[int | None, typer.Option(help="Most MLP epochs; early stopping on the "
                                                    "validation episodes [default: 60].")] =
        None,
    seed: Annotated[int | None, typer.Option(help="Split and training seed [default: 0].")] =
        None,
    test_dataset: Annotated[Path | None, typer.Option(
        help="Another dataset evaluated in full, e.g. a random-steps collection.")] = None,
    link_mass_scale: Annotated[float | None, typer.Option(
        help="analytic: factor on the model's arm link masses [default: 1.0, exact].")] =
        None,
    config: Annotated[Path | None, typer.Option(
        "--config", help="YAML file of EstimatorTrainConfig fields; options override it.")] =
        None,
    json_out: Json = False,
) -> None:
    """Train an intent estimator on o_trans histories (split by episode) and report its
    force / torque errors per payload mass and phase."""
    from dataclasses import asdict

    from paint_data.config import from_dict, load_mapping
    from paint_data.models.train_estimator import EstimatorTrainConfig, train_estimator

    given = {"history": history, "kind": kind, "epochs": epochs, "seed": seed,
             "link_mass_scale": link_mass_scale,
             "test_dataset": None if test_dataset is None else str(test_dataset)}
    fields = {**asdict(EstimatorTrainConfig(dataset=str(dataset))), **load_mapping(config)} \
        if config else {}
    fields.update({k: v for k, v in given.items() if v is not None})
    fields.update(dataset=str(dataset), out=str(out))
    cfg = from_dict(EstimatorTrainConfig, fields)
    command = " ".join(shlex.quote(a) for a in ["paint-data", *sys.argv[1:]])
    progress = Progress(TextColumn("[bold]train-estimator"), BarColumn(),
                        TextColumn("epoch {task.completed}/{task.total}"),
                        TextColumn("{task.fields[loss]}"), TimeRemainingColumn(),
                        console=console, transient=True)
    with progress:
        task = progress.add_task("fit", total=cfg.epochs if cfg.kind == "mlp" else 1, loss="")

        def update(epoch: int, record: dict) -> None:
            loss = f"val {record['val_loss']:.2f}" if "val_loss" in record else ""
            progress.update(task, completed=epoch, loss=loss)

        result = train_estimator(cfg, progress=update, command=command)
    test = result["test"]
    if json_out:
        print(json.dumps({"history": result["history"], "kind": result["kind"], "test": {
            "force_mae_n": test["force_mae_n"], "torque_mae_nm": test["torque_mae_nm"],
            "per_mass": {k: {"force_mae_n": v["force_mae_n"], "torque_mae_nm": v["torque_mae_nm"]}
                         for k, v in test["per_mass"].items()},
            "per_phase": test.get("per_phase", {})}}))
        return
    Console().print((Path(cfg.out) / "summary.md").read_text())
