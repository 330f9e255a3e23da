"""Table II reproduction: train the paper's methods and evaluate them on the same seeds.

    python pipelines/table2.py --dataset data/datasets/teacher_rhr512 \
        --teacher artifacts/teacher/teacher.onnx --out runs/table2

Methods (each in its own directory under ``--out``; a directory that already holds its
policy file is reused, delete it to retrain):

    damped_arm    the scripted PD baseline (no training)
    pure_rl_4     PPO on o_trans, H = 4, no wrench, no teacher   (train-teacher --pure-rl)
    bc_4          MSE on the teacher's action means, H = 4, no estimator (train-student)
    force_est_4   an H = 4 MLP estimator, then PPO on [o_trans, its estimate] (no KL)
    paint_1/4/8   the student: closed-form KL to the teacher, estimator trained jointly with
                  Eq. 8, H = 1 / 4 / 8, then ``--dagger-rounds`` DAgger rounds
    teacher       the privileged teacher itself (reference row)

Every method is evaluated closed loop with ``evaluate`` on the same episode seeds (2 / 4 / 8
kg, ramp-hold-ramp, flat); methods with an estimator also report its online errors. Writes
``table2.csv``, ``table2.md`` and ``table2.html`` (ours beside the paper's), ``table2.json``,
and a ``timings`` entry per method.
"""

from __future__ import annotations

import argparse
import csv
import html
import json
import time
from pathlib import Path

from paint_data.eval.evaluate import UNITS, evaluate
from paint_data.eval.paper import PAPER_METHOD_NAMES, PAPER_TABLE2
from paint_data.sim.env import EnvConfig

METHODS = ("damped_arm", "pure_rl_4", "bc_4", "force_est_4", "paint_1", "paint_4", "paint_8",
           "teacher")
METRICS = ("lin_tracking_error", "ang_tracking_error", "force_est_error", "torque_est_error",
           "ee_force", "ee_torque", "intent_alignment", "fall_rate", "payload_tilt_deg")
MASSES = ("2", "4", "8")


def _train(method: str, run: Path, args) -> tuple[str, str | None]:
    """Train ``method`` into ``run`` unless its file exists; return (policy, estimator file)."""
    from paint_data.models.student import StudentConfig, train_student
    from paint_data.models.teacher import TeacherConfig, train_teacher
    from paint_data.models.train_estimator import EstimatorTrainConfig, train_estimator

    if method == "damped_arm":
        return "damped-arm", None
    if method == "teacher":
        return f"teacher:{args.teacher}", None
    if method == "pure_rl_4":
        if not (run / "pure_rl.onnx").exists():
            train_teacher(TeacherConfig(out=str(run), privileged=False, history=4,
                                        iterations=args.rl_iterations, seed=args.seed),
                          command=f"pipelines/table2.py pure_rl_4 ({args.rl_iterations} it)")
        return f"student:{run / 'pure_rl.onnx'}", None
    if method == "force_est_4":
        estimator = run / "estimator" / "estimator.onnx"
        if not estimator.exists():
            train_estimator(EstimatorTrainConfig(dataset=args.dataset, history=4,
                                                 out=str(estimator.parent), seed=args.seed),
                            command="pipelines/table2.py force_est_4 estimator")
        if not (run / "force_estimator.onnx").exists():
            train_teacher(TeacherConfig(out=str(run), history=4, estimator=str(estimator),
                                        iterations=args.rl_iterations, seed=args.seed),
                          command=f"pipelines/table2.py force_est_4 ({args.rl_iterations} it)")
        return f"student:{run / 'force_estimator.onnx'}", str(estimator)
    history = {"bc_4": 4, "paint_1": 1, "paint_4": 4, "paint_8": 8}[method]
    bc = method == "bc_4"
    if not (run / "student.onnx").exists():
        train_student(StudentConfig(
            dataset=args.dataset, out=str(run), history=history,
            objective="mse" if bc else "kl", use_estimator=not bc, teacher=args.teacher,
            dagger_rounds=0 if bc else args.dagger_rounds, eval_episodes=0, seed=args.seed,
            threads=1),
            command=f"pipelines/table2.py {method}")
    return f"student:{run / 'student.onnx'}", None if bc else str(run / "estimator.onnx")


def run(args) -> dict:
    out = Path(args.out)
    results = {}
    base = EnvConfig(episode_seconds=20.0)
    for method in args.methods:
        started = time.perf_counter()
        policy, estimator = _train(method, out / method, args)
        trained = time.perf_counter() - started
        result = evaluate(policy, base, [float(m) for m in MASSES], args.episodes, args.seed,
                          out / method / "eval", estimator=estimator, estimator_mode="observe")
        results[method] = {"policy": policy, "estimator": estimator,
                           "per_mass": result["per_mass"],
                           "seconds": {"train": trained,
                                       "eval": time.perf_counter() - started - trained}}
        print(f"{method}: {result['per_mass']}", flush=True)
    return results


def _cell(values) -> str:
    return " / ".join("—" if v is None else f"{v:.3f}" for v in values)


def tables(results: dict) -> tuple[list[dict], str, str]:
    rows, md = [], []
    methods = list(results)
    md.append("| metric (2 / 4 / 8 kg) | " + " | ".join(
        f"{PAPER_METHOD_NAMES.get(m, m)} (ours / paper)" for m in methods) + " |")
    md.append("|---" * (len(methods) + 1) + "|")
    html_rows = []
    for metric in METRICS:
        unit = f" ({UNITS[metric]})" if UNITS.get(metric) else ""
        cells = []
        for method in methods:
            ours = [results[method]["per_mass"][m].get(metric) for m in MASSES]
            paper = PAPER_TABLE2.get(method, {}).get(metric)
            for mass, value in zip(MASSES, ours):
                rows.append({"method": method, "metric": metric, "mass_kg": mass,
                             "ours": value,
                             "paper": None if paper is None else paper[MASSES.index(mass)]})
            text = _cell(ours) + (f" ({_cell(paper)})" if paper else "")
            cells.append(text)
        md.append(f"| {metric}{unit} | " + " | ".join(cells) + " |")
        html_rows.append((metric + unit, cells))
    head = "".join(f"<th>{html.escape(PAPER_METHOD_NAMES.get(m, m))}</th>" for m in methods)
    body = "".join("<tr><td>" + html.escape(name) + "</td>" + "".join(
        f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>" for name, cells in html_rows)
    page = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>Table II</title><style>"
            "td,th{border:1px solid #ccc;padding:3px 8px;font:13px sans-serif}"
            "table{border-collapse:collapse}</style></head><body><h1>Table II reproduction</h1>"
            "<p>Each cell: ours at 2 / 4 / 8 kg, the paper's in parentheses.</p>"
            f"<table><tr><th>metric</th>{head}</tr>{body}</table></body></html>")
    return rows, "\n".join(md) + "\n", page


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", required=True, help="teacher-labelled dataset")
    parser.add_argument("--teacher", required=True, help="teacher policy file")
    parser.add_argument("--out", default="runs/table2")
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument("--episodes", type=int, default=16, help="evaluation episodes per mass")
    parser.add_argument("--rl-iterations", type=int, default=2000)
    parser.add_argument("--dagger-rounds", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    args.methods = [m for m in args.methods.split(",") if m]
    unknown = [m for m in args.methods if m not in METHODS]
    if unknown:
        parser.error(f"unknown method {unknown[0]!r}; choose from {', '.join(METHODS)}")
    started = time.perf_counter()
    results = run(args)
    rows, md, page = tables(results)
    out = Path(args.out)
    with (out / "table2.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (out / "table2.md").write_text(md)
    (out / "table2.html").write_text(page)
    (out / "table2.json").write_text(json.dumps(
        {"results": results, "seconds": time.perf_counter() - started}, indent=2))
    print(md)


if __name__ == "__main__":
    main()
