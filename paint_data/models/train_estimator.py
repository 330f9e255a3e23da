"""Train and evaluate an intent estimator on a dataset: what ``paint-data train-estimator`` runs.

    result = train_estimator(EstimatorTrainConfig(dataset="data/datasets/teacher_rhr",
                                                  history=8, out="runs/estimator_h8"))
    result["test"]["force_mae_n"]

Writes to ``out``: ``estimator.onnx`` (learned kinds), ``metrics.json`` (test, validation and
optional generalisation-set errors, overall / per mass bin / per phase, the training curve and
speed), ``summary.md`` and, for the MLP, ``loss.png``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from paint_data.config import CONFIG_FILE_NAME, write_config
from paint_data.datasets.loader import dataset_embodiment
from paint_data.errors import ConfigError
from paint_data.eval.estimation import MASS_BIN_HALF_WIDTH_KG, estimation_report
from paint_data.eval.paper import paper_estimation_errors
from paint_data.models.estimator_data import BASE_POSE_KEY, EstimatorData, check_target
from paint_data.models.run_config import RunConfig
from paint_data.sim.embodiment import check_history_length
from paint_data.validation import (
    check_count,
    check_dataset_dir,
    check_number,
)

__all__ = ["EstimatorTrainConfig", "train_estimator", "make_estimator", "KINDS",
           "PAPER_PAINT8"]

KINDS = ("mlp", "ridge", "analytic")
# Table II, PAINT-8: force / torque estimation MAE (N, N·m) at 2 / 4 / 8 kg.
PAPER_PAINT8 = paper_estimation_errors("paint_8")


@dataclass(kw_only=True)
class EstimatorTrainConfig(RunConfig):
    """One estimator training run.

    Attributes:
        dataset: training dataset directory, or a list of them read as one (e.g. the
            original collection plus rounds collected with the estimator in the loop).
        history: H, frames of o_trans per window.
        out: output directory.
        kind: ``mlp`` (the paper's estimator), ``ridge`` or ``analytic`` (Eq. 3-4).
        epochs: most MLP epochs (early stopping on validation usually ends sooner).
        batch_size: MLP windows per gradient step.
        learning_rate: MLP Adam step size.
        patience: MLP epochs without validation improvement before stopping.
        seed: split and training seed.
        val_fraction: share of episodes held out for validation (early stopping).
        test_fraction: share of episodes held out for the test set.
        test_dataset: a second dataset evaluated in full (e.g. another profile), or None.
        ridge_alpha: ridge L2 penalty.
        link_mass_scale: analytic model's arm link mass factor (1.0 exact).
        threads: torch CPU threads (None: torch's default).
        robot: in team datasets, train on robot ``robot``'s view (``"0"`` .. ``"3"``: its
            o_trans and the wrench it received) or ``"all"`` robots' views pooled; None reads
            robot 0.
        target: what the estimator learns (``estimator_data.TARGETS``): ``intent``, each
            dataset's privileged wrench (one robot: the partner's intent; every shipped
            estimator), or ``received``, the wrench through the robot's own grasp in every
            dataset, the quantity a team robot's wrench is (docs/teams.md, sixth probe).
    """

    dataset: str | list[str]
    history: int = 8
    out: str = "runs/estimator"
    kind: str = "mlp"
    epochs: int = 60
    batch_size: int = 512
    learning_rate: float = 1e-3
    patience: int = 8
    val_fraction: float = 0.1
    test_fraction: float = 0.1
    test_dataset: str | None = None
    ridge_alpha: float = 1.0
    link_mass_scale: float = 1.0
    threads: int | None = None
    robot: str | None = None
    target: str = "intent"

    def __post_init__(self) -> None:
        super().__post_init__()
        check_target(self.target, "estimator target")
        if self.robot is not None:
            self.robot = check_robot_view(self.robot, "--robot")
        if self.kind not in KINDS:
            raise ConfigError(f"unknown estimator kind {self.kind!r}; choose one of "
                              f"{', '.join(KINDS)}")
        check_history_length(self.history, "--history")
        check_count(self.epochs, "--epochs")
        check_number(self.link_mass_scale, "--link-mass-scale", 0.0, 10.0, above=True)
        for name in ("val_fraction", "test_fraction"):
            check_number(getattr(self, name), name, 0.0, 1.0)
        for path in self.dataset if isinstance(self.dataset, list | tuple) else [self.dataset]:
            check_dataset_dir(path, "--dataset")
        if self.test_dataset is not None:
            check_dataset_dir(self.test_dataset, "--test-dataset")


def check_robot_view(value, name: str) -> str:
    """``"all"`` or a robot index ``"0"`` .. ``"3"`` (as text), or ConfigError naming it."""
    text = str(value)
    if text != "all" and text not in {str(k) for k in range(4)}:
        raise ConfigError(f"{name} must be a robot index 0 to 3 or 'all', got {text!r}")
    return text


def _robot(view: str | None) -> int | str | None:
    return view if view in (None, "all") else int(view)


def make_estimator(config: EstimatorTrainConfig, embodiment: str = "arm"):
    """The unfitted estimator a config describes, for ``embodiment``'s o_trans."""
    if config.kind == "mlp":
        from paint_data.models.mlp_estimator import MLPEstimator

        return MLPEstimator(history=config.history, epochs=config.epochs,
                            batch_size=config.batch_size, learning_rate=config.learning_rate,
                            patience=config.patience, seed=config.seed, threads=config.threads,
                            embodiment=embodiment)
    if config.kind == "ridge":
        from paint_data.models.ridge_estimator import RidgeEstimator

        return RidgeEstimator(history=config.history, alpha=config.ridge_alpha,
                              embodiment=embodiment)
    if embodiment != "arm":
        raise ConfigError(f"the analytic estimator models the arm's dynamics; the dataset's "
                          f"embodiment is {embodiment!r}: use --kind mlp or ridge")
    from paint_data.estimators.analytic_estimator import AnalyticEstimator

    return AnalyticEstimator(history=config.history, link_mass_scale=config.link_mass_scale)


def _evaluate(estimator, data: EstimatorData, frames: np.ndarray) -> dict:
    pred = estimator.predict(data.inputs(frames, estimator.input_keys))
    phases = {name: mask[frames] for name, mask in data.phases.items()}
    return estimation_report(pred, data.wrench[frames], data.mass_kg[frames], phases)


def train_estimator(config: EstimatorTrainConfig,
                    progress: Callable[[int, dict], None] | None = None,
                    command: str | None = None) -> dict:
    """Fit the estimator on the training episodes, evaluate it, write the run directory."""
    out = Path(config.out)
    extra = (BASE_POSE_KEY,) if config.kind == "analytic" else ()
    data = EstimatorData(config.dataset, config.history, extra_keys=extra,
                         robot=_robot(config.robot), target=config.target)
    splits = data.split(config.val_fraction, config.test_fraction, config.seed)
    embodiment = dataset_embodiment(data.roots)
    estimator = make_estimator(config, embodiment)
    keys = estimator.input_keys
    started = time.perf_counter()
    train_x = data.inputs(splits["train"], keys)
    if config.kind == "analytic":
        estimator.fit(train_x)
    else:
        estimator.fit(train_x[keys[0]], data.wrench[splits["train"]],
                      data.windows(splits["val"]), data.wrench[splits["val"]],
                      progress=progress)
    fit_seconds = time.perf_counter() - started
    command = command or f"train_estimator({json.dumps(asdict(config))})"

    result = {"history": config.history, "kind": config.kind, "config": asdict(config),
              "embodiment": embodiment,
              "produced_by": command,
              "dataset": {"path": str(data.root), "episodes": int(len(data.episodes)),
                          "frames": len(data),
                          "split_episodes": {k: int(len(np.unique(data.episode_index[v])))
                                             for k, v in splits.items()}},
              "mass_bin_half_width_kg": MASS_BIN_HALF_WIDTH_KG,
              "test": _evaluate(estimator, data, splits["test"]),
              "val": _evaluate(estimator, data, splits["val"]),
              "fit_seconds": fit_seconds}
    if config.test_dataset:
        other = EstimatorData(config.test_dataset, config.history, extra_keys=extra,
                              robot=_robot(config.robot), target=config.target)
        result["generalisation"] = {"dataset": str(other.root),
                                    **_evaluate(estimator, other, np.arange(len(other)))}
    if config.kind == "mlp":
        curve = estimator.history_
        result["training"] = {
            "epochs_run": len(curve), "best_epoch": estimator.best_epoch_,
            "seconds_per_epoch": float(np.mean([r["seconds"] for r in curve])),
            "windows_per_s": estimator.windows_per_s_, "curve": curve}
    out.mkdir(parents=True, exist_ok=True)
    if config.kind in ("mlp", "ridge"):
        estimator.export(out / "estimator.onnx", produced_by=command,
                         dataset=result["dataset"], metrics={"test": result["test"]})
        result["model"] = str(out / "estimator.onnx")
    if config.kind == "mlp":
        from paint_data.eval.plots import plot_loss_curve

        plot_loss_curve(estimator.history_, out / "loss.png", "Eq. 8 loss (N² + (N·m)²)")
    (out / "metrics.json").write_text(json.dumps(result, indent=2))
    write_config(out / CONFIG_FILE_NAME, config, header=f"resolved config of: {command}")
    (out / "summary.md").write_text(summary_markdown(result))
    return result


def summary_markdown(result: dict) -> str:
    """The run's test errors per mass and phase as Markdown, with the paper's PAINT-8 beside."""
    test = result["test"]
    lines = [f"# Intent estimator: {result['kind']}, H = {result['history']}", "",
             f"Dataset `{result['dataset']['path']}`: {result['dataset']['episodes']} episodes, "
             f"{result['dataset']['frames']} frames; split by episode "
             f"{result['dataset']['split_episodes']}.", "",
             f"Produced by: `{result['produced_by']}`", "",
             "| slice | frames | force MAE (N) | torque MAE (N·m) | paper PAINT-8 force / torque |",
             "|---|---|---|---|---|",
             f"| test, all | {test['frames']} | {test['force_mae_n']:.2f} | "
             f"{test['torque_mae_nm']:.2f} | |"]
    for centre, row in test["per_mass"].items():
        paper = PAPER_PAINT8.get(centre)
        lines.append(f"| {centre} ± {result['mass_bin_half_width_kg']:g} kg | {row['frames']} | "
                     f"{row['force_mae_n']:.2f} | {row['torque_mae_nm']:.2f} | "
                     f"{paper[0]:.2f} / {paper[1]:.2f} |")
    for name, row in test.get("per_phase", {}).items():
        lines.append(f"| {name} phase | {row['frames']} | {row['force_mae_n']:.2f} | "
                     f"{row['torque_mae_nm']:.2f} | |")
    if "generalisation" in result:
        g = result["generalisation"]
        lines.append(f"| `{Path(g['dataset']).name}` (all) | {g['frames']} | "
                     f"{g['force_mae_n']:.2f} | {g['torque_mae_nm']:.2f} | |")
    if "training" in result:
        t = result["training"]
        lines += ["", f"Training: {t['epochs_run']} epochs (best {t['best_epoch']}), "
                      f"{t['seconds_per_epoch']:.1f} s per epoch, {t['windows_per_s']:,.0f} "
                      "windows/s."]
    return "\n".join(lines) + "\n"
