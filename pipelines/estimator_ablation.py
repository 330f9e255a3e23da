"""History ablation of the intent estimators: H x {MLP, ridge, analytic exact / perturbed}.

    python pipelines/estimator_ablation.py --dataset data/datasets/teacher_rhr512 \
        --test-dataset data/datasets/teacher_rs --out runs/estimator_ablation

Every method is trained (where it learns) and tested on the same episode split of
``--dataset``; the analytic estimator (Eq. 3-4) runs with the exact arm model and with every
arm link's mass and inertia scaled by 0.9 and 1.1. Writes ``ablation.csv`` (one row per
method x H x slice), ``ablation.md`` (test force / torque MAE per mass, the paper's PAINT-1/4/8
beside) and ``ablation.png`` (MAE against H), and each run's directory under ``runs/``.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

from paint_data.eval.paper import paper_estimation_errors
from paint_data.models.train_estimator import EstimatorTrainConfig, train_estimator

METHODS = {  # label: config fields
    "mlp": {"kind": "mlp"},
    "ridge": {"kind": "ridge"},
    "analytic": {"kind": "analytic"},
    "analytic (links -10%)": {"kind": "analytic", "link_mass_scale": 0.9},
    "analytic (links +10%)": {"kind": "analytic", "link_mass_scale": 1.1},
}
PAPER = {h: paper_estimation_errors(f"paint_{h}") for h in (1, 4, 8)}


def run(dataset: str, test_dataset: str | None, histories: list[int], out: Path,
        epochs: int, seed: int) -> list[dict]:
    rows = []
    for label, fields in METHODS.items():
        for h in histories:
            run_dir = out / "runs" / f"{label.replace(' ', '_').replace('%', 'pct')}_h{h}"
            started = time.perf_counter()
            result = train_estimator(EstimatorTrainConfig(
                dataset=dataset, history=h, out=str(run_dir), epochs=epochs, seed=seed,
                test_dataset=test_dataset, **fields),
                command=f"pipelines/estimator_ablation.py ({label}, H={h})")
            seconds = time.perf_counter() - started
            slices = {"all": result["test"], **{f"{m} kg": v for m, v in
                                                result["test"]["per_mass"].items()}}
            if "generalisation" in result:
                slices["random-steps"] = result["generalisation"]
            for name, value in slices.items():
                rows.append({"method": label, "history": h, "slice": name,
                             "force_mae_n": value["force_mae_n"],
                             "torque_mae_nm": value["torque_mae_nm"], "frames": value["frames"],
                             "seconds": seconds})
            print(f"{label:24s} H={h:2d}  force {result['test']['force_mae_n']:.2f} N  torque "
                  f"{result['test']['torque_mae_nm']:.2f} N·m  ({seconds:.0f} s)", flush=True)
    return rows


def markdown(rows: list[dict], histories: list[int]) -> str:
    masses = ["2 kg", "4 kg", "8 kg"]
    lines = ["Test-set force MAE (N) / torque MAE (N·m) at 2 / 4 / 8 kg (all masses in the last "
             "columns).", "",
             "| method | H | force 2/4/8 kg | torque 2/4/8 kg | force, all | torque, all | "
             "random-steps force / torque |", "|---|---|---|---|---|---|---|"]
    index = {(r["method"], r["history"], r["slice"]): r for r in rows}
    for method in METHODS:
        for h in histories:
            if (method, h, "all") not in index:
                continue
            cells = [index[(method, h, m)] for m in masses]
            force = " / ".join(f"{c['force_mae_n']:.2f}" for c in cells)
            torque = " / ".join(f"{c['torque_mae_nm']:.2f}" for c in cells)
            total = index[(method, h, "all")]
            gen = index.get((method, h, "random-steps"))
            gen_text = f"{gen['force_mae_n']:.2f} / {gen['torque_mae_nm']:.2f}" if gen else ""
            lines.append(f"| {method} | {h} | {force} | {torque} | {total['force_mae_n']:.2f} | "
                         f"{total['torque_mae_nm']:.2f} | {gen_text} |")
    for h, paper in PAPER.items():
        force = " / ".join(f"{paper[m][0]:.2f}" for m in ("2", "4", "8"))
        torque = " / ".join(f"{paper[m][1]:.2f}" for m in ("2", "4", "8"))
        lines.append(f"| paper PAINT-{h} (Table II) | {h} | {force} | {torque} | | | |")
    return "\n".join(lines) + "\n"


def plot(rows: list[dict], histories: list[int], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from paint_data.eval.plots import history_axis

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for method in METHODS:
        picked = [r for r in rows if r["method"] == method and r["slice"] == "all"]
        if not picked:
            continue
        hs = [r["history"] for r in picked]
        axes[0].plot(hs, [r["force_mae_n"] for r in picked], marker="o", label=method)
        axes[1].plot(hs, [r["torque_mae_nm"] for r in picked], marker="o", label=method)
    for ax, unit, k in ((axes[0], "force MAE (N)", 0), (axes[1], "torque MAE (N·m)", 1)):
        paper_h = sorted(PAPER)
        ax.plot(paper_h, [sum(PAPER[h][m][k] for m in ("2", "4", "8")) / 3 for h in paper_h],
                "k--", marker="x", label="paper PAINT-H (mean of 2/4/8 kg)")
        history_axis(ax, histories, unit, log_y=True)
    axes[1].legend(fontsize=7)
    fig.suptitle("Intent estimation error on held-out episodes")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", required=True, help="training dataset")
    parser.add_argument("--test-dataset", default=None, help="generalisation dataset")
    parser.add_argument("--histories", default="1,2,4,8,16", help="H values")
    parser.add_argument("--epochs", type=int, default=60, help="most MLP epochs")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("runs/estimator_ablation"))
    args = parser.parse_args()
    histories = [int(h) for h in args.histories.split(",")]
    args.out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    rows = run(args.dataset, args.test_dataset, histories, args.out, args.epochs, args.seed)
    with (args.out / "ablation.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    table = markdown(rows, histories)
    (args.out / "ablation.md").write_text(table)
    plot(rows, histories, args.out / "ablation.png")
    (args.out / "ablation.json").write_text(json.dumps(
        {"rows": rows, "seconds": time.perf_counter() - started}, indent=2))
    print(table)
    print(f"total {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
