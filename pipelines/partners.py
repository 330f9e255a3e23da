"""Partner-agnostic evaluation (issue 16): every shipped method x every partner, zero-shot, and
the intent estimator's error per partner.

    python pipelines/partners.py --out runs/partners

Stage 1, the partner matrix: methods x partners {scripted, impedance-leader, human-walker,
robot-leader} x 2 / 4 / 8 kg x flat / rough (5 cm), ``--episodes`` per cell, the same seeds
for every method, nothing retrained. Methods: ``paint_8`` (the shipped student; the shipped
estimator observes, so its online error is reported), ``teacher`` (privileged: acts on the
wrench the leader applies), ``teacher_est`` (the teacher acting on the shipped estimator's
estimate: the online error with the estimate in the loop) and ``damped_arm``; with
``--table2 DIR`` (a finished ``pipelines/table2.py`` run) also the rest of Table II's methods
as that run trained them: ``pure_rl_4``, ``bc_4``, ``force_est_4``, ``paint_1``, ``paint_4``
(their estimators observe). ``--add`` runs only the ``--methods`` given and merges their rows
into the matrix already in ``--out``. Metrics: Table
II's, payload tilt, success, and the leader's effort (mean and 95th percentile force, impulse
per metre), the handle's deviation from the leader's hidden path and SPARC
(:mod:`paint_data.eval.partner_metrics`). Writes ``matrix.csv``, ``matrix.md``,
``effort.png`` and one trace figure per partner (``trace_<partner>.png``).

Stage 2 (``--estimators``), the estimator per partner: teacher datasets of every partner and
of ``random-steps`` (``--train-episodes`` each, seed 101, 0-10 kg), an estimator trained on
their mix, one DAgger round on the mix (the teacher acting on the mixed estimator's estimate
for every source, seed 111, the true wrench recorded; retrained on both), then, on fresh test
datasets (seed 202), the offline force / torque MAE of the shipped (scripted-only), the mixed
and the mixed + DAgger estimator, and their online error with each driving the teacher (4 kg).
Writes ``estimators.md`` / ``.json``.
"""

from __future__ import annotations

import argparse
import csv
import functools
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from paint_data.eval.evaluate import evaluate
from paint_data.sim.env_config import EnvConfig
from paint_data.sim.leaders import LEADERS, LeaderConfig
from paint_data.sim.profiles import ProfileConfig
from paint_data.sim.terrain import TerrainConfig
from paint_data.threads import available_cpus

MASSES_KG = (2.0, 4.0, 8.0)
TERRAINS = ("flat", "rough")
METRICS = ("lin_tracking_error", "ang_tracking_error", "intent_alignment", "payload_tilt_deg",
           "fall_rate", "leader_force_mean_n", "leader_force_p95_n", "leader_impulse_n_s_per_m",
           "path_deviation_m", "sparc", "force_est_error", "torque_est_error")
TABLE_METRICS = ("leader_force_mean_n", "leader_impulse_n_s_per_m", "intent_alignment",
                 "lin_tracking_error", "path_deviation_m", "sparc", "payload_tilt_deg",
                 "fall_rate", "force_est_error")


TABLE2_METHODS = ("pure_rl_4", "bc_4", "force_est_4", "paint_1", "paint_4")


@functools.cache
def _table2_results(summary: str) -> dict:
    """The methods of a ``table2.json`` (read once per process, not once per cell)."""
    return json.loads(Path(summary).read_text())["results"]


def _table2_method(method: str, table2: Path | None) -> tuple[str, str | None, str]:
    """(policy, estimator, mode) of ``method`` as the Table II run in ``table2`` trained it."""
    if table2 is None:
        raise SystemExit(f"error: method {method!r} comes from a Table II run: pass --table2 "
                         "DIR (the --out of pipelines/table2.py)")
    summary = table2 / "table2.json"
    if not summary.exists():
        raise SystemExit(f"error: --table2 {table2} holds no table2.json; run "
                         "pipelines/table2.py --out there first")
    results = _table2_results(str(summary))
    if method not in results:
        raise SystemExit(f"error: {summary} has no {method!r} row; it has "
                         + ", ".join(results))
    return results[method]["policy"], results[method]["estimator"], "observe"


def _policy(method: str, args) -> tuple[str, str | None, str]:
    if method in TABLE2_METHODS:
        return _table2_method(method, args.table2)
    if method == "paint_8":
        return f"student:{args.student}", args.estimator, "observe"
    if method == "teacher":
        return f"teacher:{args.teacher}", None, "drive"
    if method == "teacher_est":
        return f"teacher:{args.teacher}", args.estimator, "drive"
    if method == "damped_arm":
        return "damped-arm", None, "drive"
    raise SystemExit(f"error: unknown method {method!r}; choose paint_8, teacher, teacher_est, "
                     "damped_arm or (with --table2) " + ", ".join(TABLE2_METHODS))


def run_cell(job: dict) -> dict:
    args = job.pop("args")
    policy, estimator, mode = _policy(job["method"], args)
    base = EnvConfig(leader=LeaderConfig(kind=job["partner"]),
                     terrain=TerrainConfig(kind=job["terrain"]),
                     episode_seconds=args.seconds, nthread=1)
    out = None
    if job["terrain"] == "flat" and job["mass"] == 4.0 and job["method"] == "paint_8":
        out = args.out / "cells" / f"{job['partner']}"  # the trace figure of this partner
    started = time.perf_counter()
    result = evaluate(policy, base, masses=[job["mass"]], episodes=args.episodes,
                      seed=args.seed, estimator=estimator, estimator_mode=mode, out=out,
                      clip=False, report_partner=True)
    key = next(iter(result["per_mass"]))
    metrics, errors = result["per_mass"][key], result["per_mass_se"][key]
    row = dict(job)
    for name in METRICS:
        row[name] = metrics.get(name, float("nan"))
        row[f"{name}_se"] = errors.get(name, float("nan"))
    row["seconds"] = time.perf_counter() - started
    return row


def _cell(row: dict, name: str) -> str:
    value, se = row.get(name, float("nan")), row.get(f"{name}_se", float("nan"))
    if value != value:
        return "—"
    digits = 1 if name.startswith("leader_") or name == "payload_tilt_deg" else 3
    return f"{value:.{digits}f}" + (f" ± {se:.{digits}f}" if se == se else "")


def matrix_markdown(rows: list[dict], args) -> str:
    lines = ["# Partner matrix (zero-shot, the same seeds for every method)", "",
             f"{args.episodes} episodes of {args.seconds:g} s per cell, seed {args.seed}; ± one "
             "standard error over episodes. Leader effort: mean planar force (N) and impulse "
             "per metre travelled (N·s/m); lower is less work for the leader.", ""]
    for terrain in TERRAINS:
        for mass in MASSES_KG:
            lines += [f"## {terrain}, {mass:g} kg", "",
                      "| partner | method | " + " | ".join(TABLE_METRICS) + " |",
                      "|---" * (len(TABLE_METRICS) + 2) + "|"]
            for partner in LEADERS:
                for r in rows:
                    if (r["terrain"], r["mass"], r["partner"]) == (terrain, mass, partner):
                        lines.append(f"| {partner} | {r['method']} | " + " | ".join(
                            _cell(r, n) for n in TABLE_METRICS) + " |")
            lines.append("")
    lines += ["## Does PAINT-8 need the least leader effort and keep the best alignment?", "",
              "Per partner, terrain and mass, among the deployable methods (every method but "
              "the privileged teacher, which is a reference): the one whose "
              "leader needed the least impulse per metre travelled (the scripted partner pushes "
              "the same whatever the robot does, so only per metre tells the methods apart), "
              "the least mean force (emergent leaders), and the best intent alignment.", "",
              "| terrain | mass | partner | least impulse per metre | least mean force | best "
              "alignment |", "|---" * 6 + "|"]
    for terrain in TERRAINS:
        for mass in MASSES_KG:
            for partner in LEADERS:
                cell = [r for r in rows if (r["terrain"], r["mass"], r["partner"]) ==
                        (terrain, mass, partner) and r["method"] != "teacher"]
                if not cell:
                    continue
                impulse = min(cell, key=lambda r: r["leader_impulse_n_s_per_m"])
                force = ("— (fixed push)" if partner == "scripted" else
                         min(cell, key=lambda r: r["leader_force_mean_n"])["method"])
                align = max(cell, key=lambda r: r["intent_alignment"])
                lines.append(f"| {terrain} | {mass:g} | {partner} | {impulse['method']} | "
                             f"{force} | {align['method']} |")
    return "\n".join(lines) + "\n"


def effort_figure(rows: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = list(dict.fromkeys(r["method"] for r in rows))
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    width = 0.8 / len(methods)
    for ax, name, label in ((axes[0], "leader_force_mean_n", "mean leader force (N)"),
                            (axes[1], "intent_alignment", "intent alignment")):
        for j, method in enumerate(methods):
            cells = [next((r for r in rows if r["method"] == method and r["partner"] == p
                           and r["terrain"] == "flat" and r["mass"] == 4.0), None)
                     for p in LEADERS]
            xs = [k + (j - (len(methods) - 1) / 2) * width for k in range(len(LEADERS))]
            ax.bar(xs, [c[name] if c else np.nan for c in cells], width,
                   yerr=[c[f"{name}_se"] if c else 0 for c in cells], capsize=2, label=method)
        ax.set_xticks(range(len(LEADERS)), LEADERS, fontsize=8)
        ax.set_ylabel(label)
        ax.set_title(f"{label}, flat, 4 kg")
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "effort.png", dpi=120)
    plt.close(fig)


def _collect(out: Path, partner: str, profile: str, episodes: int, seed: int, teacher: str,
             estimator: str | None = None):
    from paint_data.collect.run import CollectConfig, collect

    env = EnvConfig(leader=LeaderConfig(kind=partner), profile=ProfileConfig(name=profile))
    if not (out / "meta" / "info.json").exists():
        collect(CollectConfig(out=str(out), policy=f"teacher:{teacher}", episodes=episodes,
                              env=env, seed=seed, workers=2, formats=("lerobot",),
                              estimator=estimator))
    return out


def _offline_error(estimator_path: str, dataset: Path) -> dict:
    from paint_data.eval.estimation import estimation_errors
    from paint_data.formats.estimator_file import load_estimator
    from paint_data.models.estimator_data import EstimatorData

    estimator = load_estimator(estimator_path)
    data = EstimatorData(str(dataset), estimator.history)
    frames = np.arange(len(data))
    pred = estimator.predict(data.inputs(frames, estimator.input_keys))
    return estimation_errors(pred, data.wrench)


def estimator_study(args) -> None:
    from paint_data.models.train_estimator import EstimatorTrainConfig, train_estimator

    data = args.out / "data"
    sources = [(p, "ramp-hold-ramp") for p in LEADERS] + [("scripted", "random-steps")]
    train, test = {}, {}
    for partner, profile in sources:
        name = partner if profile == "ramp-hold-ramp" else "random-steps"
        train[name] = _collect(data / f"train_{name}", partner, profile, args.train_episodes,
                               101, args.teacher)
        test[name] = _collect(data / f"test_{name}", partner, profile, args.test_episodes, 202,
                              args.teacher)
    mixed_dir = args.out / "estimator_mixed"
    if not (mixed_dir / "estimator.onnx").exists():
        train_estimator(EstimatorTrainConfig(dataset=[str(p) for p in train.values()],
                                             history=8, out=str(mixed_dir), threads=2),
                        command="pipelines/partners.py --estimators")
    dagger = {name: _collect(data / f"dagger_{name}", partner, profile, args.train_episodes,
                             111, args.teacher, str(mixed_dir / "estimator.onnx"))
              for (partner, profile), name in zip(sources, train)}
    dagger_dir = args.out / "estimator_mixed_dagger"
    if not (dagger_dir / "estimator.onnx").exists():
        train_estimator(EstimatorTrainConfig(
            dataset=[str(p) for p in [*train.values(), *dagger.values()]], history=8,
            out=str(dagger_dir), threads=2), command="pipelines/partners.py --estimators")
    estimators = {"scripted-only (shipped)": args.estimator,
                  "mixed": str(mixed_dir / "estimator.onnx"),
                  "mixed + DAgger": str(dagger_dir / "estimator.onnx")}
    results = {}
    for label, path in estimators.items():
        for name, dataset in test.items():
            offline = _offline_error(path, dataset)
            partner = name if name != "random-steps" else "scripted"
            profile = "random-steps" if name == "random-steps" else "ramp-hold-ramp"
            base = EnvConfig(leader=LeaderConfig(kind=partner),
                             profile=ProfileConfig(name=profile), episode_seconds=args.seconds,
                             nthread=2)
            online = evaluate(f"teacher:{args.teacher}", base, masses=[4.0],
                              episodes=args.episodes, seed=args.seed, estimator=path,
                              clip=False)["per_mass"]["4"]
            results[f"{label}|{name}"] = {
                "offline_force_n": offline["force_mae_n"],
                "offline_torque_nm": offline["torque_mae_nm"],
                "online_force_n": online["force_est_error"],
                "online_torque_nm": online["torque_est_error"],
                "online_lin_tracking": online["lin_tracking_error"]}
            print(label, name, {k: round(v, 3) for k, v in results[f"{label}|{name}"].items()},
                  flush=True)
    lines = ["# The intent estimator per partner", "",
             f"Offline: test datasets of {args.test_episodes} teacher episodes per source "
             "(seed 202, 0-10 kg), every frame. Online: the teacher acting on the estimate, "
             f"{args.episodes} episodes at 4 kg (seed {args.seed}). Force / torque MAE (N / N·m)"
             ", linear tracking (m/s).", "",
             "| estimator | partner / profile | offline force | offline torque | online force "
             "| online torque | online tracking |", "|---" * 7 + "|"]
    for key, r in results.items():
        label, name = key.split("|")
        lines.append(f"| {label} | {name} | {r['offline_force_n']:.2f} | "
                     f"{r['offline_torque_nm']:.2f} | {r['online_force_n']:.2f} | "
                     f"{r['online_torque_nm']:.2f} | {r['online_lin_tracking']:.3f} |")
    reference = {label: results[f"{label}|scripted"]["online_force_n"] for label in estimators}
    lines += ["", "Online force error relative to the same estimator on the scripted "
                  "ramp-hold-ramp partner (goal: within 1.5×):", ""]
    for key, r in results.items():
        label, name = key.split("|")
        lines.append(f"- {label}, {name}: {r['online_force_n'] / reference[label]:.2f}×")
    (args.out / "estimators.md").write_text("\n".join(lines) + "\n")
    (args.out / "estimators.json").write_text(json.dumps(results, indent=2))
    print(f"written: {args.out}/estimators.md")


def rewrite_tables(out: Path, args) -> None:
    """Rewrite matrix.md and effort.png from an earlier run's matrix.json (no simulation)."""
    rows = json.loads((out / "matrix.json").read_text())
    (out / "matrix.md").write_text(matrix_markdown(rows, args))
    effort_figure(rows, out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--student", default="artifacts/student/student.onnx")
    parser.add_argument("--teacher", default="artifacts/teacher/teacher.onnx")
    parser.add_argument("--estimator", default="artifacts/estimator/estimator.onnx")
    parser.add_argument("--methods", default="paint_8,teacher,teacher_est,damped_arm",
                        type=lambda text: [m for m in text.split(",") if m])
    parser.add_argument("--table2", type=Path, default=None,
                        help="a pipelines/table2.py run: its methods join the matrix")
    parser.add_argument("--add", action="store_true",
                        help="merge the --methods' rows into the matrix already in --out")
    parser.add_argument("--episodes", type=int, default=16, help="episodes per cell")
    parser.add_argument("--seconds", type=float, default=20.0, help="episode length (s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=available_cpus())
    parser.add_argument("--estimators", action="store_true",
                        help="also run stage 2, the estimator per partner")
    parser.add_argument("--only-estimators", action="store_true",
                        help="run stage 2 alone")
    parser.add_argument("--train-episodes", type=int, default=64)
    parser.add_argument("--test-episodes", type=int, default=16)
    parser.add_argument("--out", type=Path, default=Path("runs/partners"))
    parser.add_argument("--tables-only", action="store_true",
                        help="rewrite matrix.md and effort.png from matrix.json in --out")
    args = parser.parse_args()
    if args.tables_only:
        rewrite_tables(args.out, args)
        return
    for method in args.methods:
        _policy(method, args)
    args.out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    if not args.only_estimators:
        jobs = [dict(method=m, partner=p, mass=mass, terrain=t, args=args)
                for m in args.methods for p in LEADERS for t in TERRAINS for mass in MASSES_KG]
        rows = []
        with ProcessPoolExecutor(args.workers) as pool:
            for k, row in enumerate(pool.map(run_cell, jobs), 1):
                rows.append(row)
                print(f"[{k}/{len(jobs)}] {row['method']} {row['partner']} {row['terrain']} "
                      f"{row['mass']:g} kg: effort {row['leader_force_mean_n']:.1f} N, alignment "
                      f"{row['intent_alignment']:.3f} ({row['seconds']:.0f} s)", flush=True)
        if args.add and (args.out / "matrix.json").exists():
            kept = [r for r in json.loads((args.out / "matrix.json").read_text())
                    if r["method"] not in args.methods]
            rows = kept + rows
        with open(args.out / "matrix.csv", "w", newline="") as stream:
            writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        (args.out / "matrix.md").write_text(matrix_markdown(rows, args))
        (args.out / "matrix.json").write_text(json.dumps(rows, indent=2, default=float))
        effort_figure(rows, args.out)
        for partner in LEADERS:
            trace = args.out / "cells" / partner / "partner_4kg.png"
            if trace.exists():
                trace.replace(args.out / f"trace_{partner}.png")
        print(f"written: {args.out}/matrix.md, .csv, .json, effort.png, trace_*.png "
              f"({time.perf_counter() - started:.0f} s)")
    if args.estimators or args.only_estimators:
        estimator_study(args)


if __name__ == "__main__":
    main()
