"""The paper's scalability sweeps (Sec. V-C): one robot vs decentralised teams of 2-4.

    python pipelines/scalability.py --student artifacts/student/student.onnx \
        --teacher artifacts/teacher/teacher.onnx --out runs/scalability

Every robot of a team runs its own copy of the same single-robot weights on its own
observation (zero-shot: no retraining, no communication). Sweeps, on the same episode seeds
for every method:

    mass       R in {1, 2, 3, 4} x payload mass in {12, 16, 20, 24, 28} kg, long box, flat
    geometry   R x payload in {long, sofa, desk, barrel} at ``--geometry-mass`` kg, flat
    rough      R in {2, 3, 4} on rough ground (5 cm), long box, ``--geometry-mass`` kg

Methods: ``paint_8`` (the shipped PAINT-8 student, with the shipped estimator observing each
robot's o_trans, so its online error against the wrench that robot received is reported),
``teacher`` (the privileged teacher on each robot's own received wrench, what PAINT's
estimator must infer), ``teacher_leader`` (the teacher on the leader's intent expressed at its
own grasp, ``EnvConfig.team_wrench="leader"``: an oracle no robot can sense) and
``damped_arm``. ``--merge`` keeps the rows of methods not run this time from an earlier
``scalability.json`` in ``--out``. Writes ``scalability.csv`` (every metric with its standard error
over episodes), ``scalability.md`` (the paper's layout: intent alignment vs mass, one line
per team size, the paper's numbers beside; then geometry and rough terrain), ``mass.png``,
``geometry.png`` and ``scalability.json``.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from paint_data.eval.evaluate import evaluate
from paint_data.sim.env_config import EnvConfig
from paint_data.sim.scene import GRASP_LAYOUTS, PayloadConfig
from paint_data.sim.terrain import TerrainConfig
from paint_data.threads import available_cpus

MASSES_KG = (12.0, 16.0, 20.0, 24.0, 28.0)
TEAM_SIZES = (1, 2, 3, 4)
GEOMETRIES = ("long", "sofa", "desk", "barrel")
METRICS = ("intent_alignment", "payload_alignment", "spacing_cov", "payload_tilt_deg",
           "internal_force_share", "success_rate", "fall_rate", "lin_tracking_error",
           "ang_tracking_error", "force_est_error", "torque_est_error")
# Paper (Sec. V-C, Fig. multi_agent_quantitative; real two-robot trials, Fig.
# multi_agent_comparison): only these numbers are printed.
PAPER = {"single_robot_alignment_12kg": 0.63, "single_robot_alignment_28kg": 0.25,
         "team_alignment_range": (0.70, 0.77), "two_robot_spacing_cov": (0.09, 0.12),
         "two_robot_tilt_deg": (5.1, 7.6)}


def _jobs(args) -> list[dict]:
    jobs = []
    for method in args.methods:
        for robots in TEAM_SIZES:
            for mass in args.masses:
                jobs.append(dict(method=method, sweep="mass", robots=robots, payload="long",
                                 mass=mass, terrain="flat"))
            for payload in GEOMETRIES:
                if robots in GRASP_LAYOUTS[payload]:
                    jobs.append(dict(method=method, sweep="geometry", robots=robots,
                                     payload=payload, mass=args.geometry_mass, terrain="flat"))
            if robots > 1:
                jobs.append(dict(method=method, sweep="rough", robots=robots, payload="long",
                                 mass=args.geometry_mass, terrain="rough"))
    return jobs


def _policy(method: str, args) -> tuple[str, str | None, str]:
    """(policy name, estimator file, estimator mode) of ``method``."""
    if method == "paint_8":
        return f"student:{args.student}", args.estimator, "observe"
    if method in ("teacher", "teacher_leader"):
        return f"teacher:{args.teacher}", None, "drive"
    if method == "damped_arm":
        return "damped-arm", None, "drive"
    raise SystemExit(f"error: unknown method {method!r}")


def run_job(job: dict, episodes: int, seconds: float, seed: int) -> dict:
    """Evaluate one (method, team size, payload, mass, terrain) cell; its metrics and SEs."""
    policy, estimator, mode = _policy(job["method"], job["args"])
    terrain = TerrainConfig(kind=job["terrain"])  # rough: 5 cm bumps (the default)
    base = EnvConfig(robots=job["robots"], payload=PayloadConfig(preset=job["payload"]),
                     terrain=terrain, episode_seconds=seconds, nthread=1,
                     grasp_time_constant_s=job["args"].grasp_time_constant,
                     team_wrench="leader" if job["method"] == "teacher_leader" else "received")
    started = time.perf_counter()
    result = evaluate(policy, base, masses=[job["mass"]], episodes=episodes, seed=seed,
                      estimator=estimator, estimator_mode=mode, clip=False, report_team=True)
    key = next(iter(result["per_mass"]))
    row = {k: v for k, v in job.items() if k != "args"}
    metrics, errors = result["per_mass"][key], result["per_mass_se"][key]
    for name in METRICS:
        row[name] = metrics.get(name, float("nan"))
        row[f"{name}_se"] = errors.get(name, float("nan"))
    falls = metrics.get("falls_per_robot")
    row["falls_per_robot"] = (";".join(f"{f:.3f}" for f in falls) if falls
                              else f"{row['fall_rate']:.3f}")
    row["seconds"] = time.perf_counter() - started
    return row


def _cell(row: dict, name: str, digits: int = 3) -> str:
    value, se = row.get(name, float("nan")), row.get(f"{name}_se", float("nan"))
    if value != value:
        return "—"
    return f"{value:.{digits}f}" + (f" ± {se:.{digits}f}" if se == se else "")


def markdown(rows: list[dict], args) -> str:
    lines = ["# Scalability: one robot vs decentralised teams (same single-robot weights)", "",
             f"{args.episodes} episodes of {args.seconds:g} s per cell (ramp-hold-ramp), "
             f"seed {args.seed}, grasp weld time constant {args.grasp_time_constant:g} s; ± one "
             "standard error over episodes. Intent alignment is the "
             "paper's cos(F_leader, v_ee) (world frame, steps with ||F|| >= 5 N), averaged "
             "over robots.", ""]
    for method in args.methods:
        mine = [r for r in rows if r["method"] == method]
        lines += [f"## {method}: intent alignment vs payload mass (long box, flat)", "",
                  "| robots | " + " | ".join(f"{m:g} kg" for m in args.masses) + " |",
                  "|---" * (len(args.masses) + 1) + "|"]
        for robots in TEAM_SIZES:
            cells = [next((_cell(r, "intent_alignment") for r in mine if r["sweep"] == "mass"
                           and r["robots"] == robots and r["mass"] == m), "—")
                     for m in args.masses]
            lines.append(f"| {robots} | " + " | ".join(cells) + " |")
        lines += ["", f"paper: one robot {PAPER['single_robot_alignment_12kg']} (12 kg) → "
                      f"{PAPER['single_robot_alignment_28kg']} (28 kg); teams of 2-4 "
                      f"{PAPER['team_alignment_range'][0]}-{PAPER['team_alignment_range'][1]}.",
                  "", f"### {method}: every metric of the mass sweep", "",
                  "| robots | mass (kg) | " + " | ".join(METRICS) + " | falls per robot |",
                  "|---" * (len(METRICS) + 3) + "|"]
        for r in (r for r in mine if r["sweep"] == "mass"):
            lines.append(f"| {r['robots']} | {r['mass']:g} | " + " | ".join(
                _cell(r, name) for name in METRICS) + f" | {r['falls_per_robot']} |")
        lines += ["", f"### {method}: payload geometry at {args.geometry_mass:g} kg, and "
                      "rough ground (5 cm, long box)", "",
                  "| sweep | payload | robots | " + " | ".join(METRICS) + " |",
                  "|---" * (len(METRICS) + 3) + "|"]
        for r in (r for r in mine if r["sweep"] in ("geometry", "rough")):
            lines.append(f"| {r['sweep']} | {r['payload']} | {r['robots']} | " + " | ".join(
                _cell(r, name) for name in METRICS) + " |")
        lines.append("")
    two = [r for r in rows if r["method"] == "paint_8" and r["sweep"] == "geometry"
           and r["payload"] == "long" and r["robots"] == 2]
    if two:
        r = two[0]
        lines += ["## Two robots, long box (the paper's real-robot trials: 8 kg)", "",
                  f"PAINT-8 at {args.geometry_mass:g} kg: spacing CoV {_cell(r, 'spacing_cov')}, "
                  f"payload tilt {_cell(r, 'payload_tilt_deg', 1)}° (paper, real robots: "
                  f"CoV {PAPER['two_robot_spacing_cov'][0]}-{PAPER['two_robot_spacing_cov'][1]}"
                  f", tilt {PAPER['two_robot_tilt_deg'][0]}-{PAPER['two_robot_tilt_deg'][1]}°).",
                  ""]
    return "\n".join(lines) + "\n"


def figures(rows: list[dict], args, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = args.methods
    fig, axes = plt.subplots(1, len(methods), figsize=(4.2 * len(methods), 3.6), sharey=True,
                             squeeze=False)
    for ax, method in zip(axes[0], methods):
        for robots in TEAM_SIZES:
            cells = sorted((r for r in rows if r["method"] == method and r["sweep"] == "mass"
                            and r["robots"] == robots), key=lambda r: r["mass"])
            if not cells:
                continue
            ax.errorbar([r["mass"] for r in cells], [r["intent_alignment"] for r in cells],
                        yerr=[r["intent_alignment_se"] for r in cells], marker="o",
                        capsize=3, label=f"{robots} robot{'s' if robots > 1 else ''}")
        ax.plot([12, 28], [PAPER["single_robot_alignment_12kg"],
                           PAPER["single_robot_alignment_28kg"]], "k:", label="paper, 1 robot")
        ax.axhspan(*PAPER["team_alignment_range"], color="0.85", zorder=0,
                   label="paper, teams 2-4")
        ax.set_title(method)
        ax.set_xlabel("payload mass (kg)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("intent alignment cos(F, v_ee)")
    axes[0][-1].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(out / "mass.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(1, len(methods), figsize=(4.2 * len(methods), 3.6), sharey=True,
                             squeeze=False)
    width = 0.2
    for ax, method in zip(axes[0], methods):
        for j, robots in enumerate(TEAM_SIZES):
            xs, ys, es = [], [], []
            for g, payload in enumerate(GEOMETRIES):
                cell = [r for r in rows if r["method"] == method and r["sweep"] == "geometry"
                        and r["robots"] == robots and r["payload"] == payload]
                if cell:
                    xs.append(g + (j - 1.5) * width)
                    ys.append(cell[0]["intent_alignment"])
                    es.append(cell[0]["intent_alignment_se"])
            ax.bar(xs, ys, width, yerr=es, capsize=2, label=f"{robots}")
        ax.set_xticks(range(len(GEOMETRIES)), GEOMETRIES)
        ax.set_title(f"{method}, {args.geometry_mass:g} kg")
        ax.grid(alpha=0.3, axis="y")
    axes[0][0].set_ylabel("intent alignment")
    axes[0][-1].legend(title="robots", fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "geometry.png", dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--student", default="artifacts/student/student.onnx",
                        help="the PAINT-8 student policy file")
    parser.add_argument("--teacher", default="artifacts/teacher/teacher.onnx",
                        help="the teacher policy file")
    parser.add_argument("--estimator", default="artifacts/estimator/estimator.onnx",
                        help="estimator observing each PAINT-8 robot (online error)")
    parser.add_argument("--methods", default="paint_8,teacher,teacher_leader,damped_arm",
                        type=lambda text: [m for m in text.split(",") if m],
                        help="comma-separated subset of paint_8, teacher, teacher_leader, "
                             "damped_arm")
    parser.add_argument("--merge", action="store_true",
                        help="keep the other methods' rows of an earlier run in --out")
    parser.add_argument("--episodes", type=int, default=16, help="episodes per cell")
    parser.add_argument("--seconds", type=float, default=20.0, help="episode length (s)")
    parser.add_argument("--geometry-mass", type=float, default=16.0,
                        help="payload mass of the geometry and rough sweeps (kg)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--grasp-time-constant", type=float, default=0.02,
                        help="grasp weld time constant (s): 0.02 rigid, 0.1-0.2 compliant")
    parser.add_argument("--masses", default=",".join(f"{m:g}" for m in MASSES_KG),
                        type=lambda text: [float(m) for m in text.split(",") if m],
                        help="payload masses of the mass sweep (kg), comma separated")
    parser.add_argument("--sweeps", default="mass,geometry,rough",
                        type=lambda text: [s for s in text.split(",") if s],
                        help="comma-separated subset of mass, geometry, rough")
    parser.add_argument("--workers", type=int, default=available_cpus(),
                        help="cells evaluated side by side (one core each)")
    parser.add_argument("--out", type=Path, default=Path("runs/scalability"))
    args = parser.parse_args()
    for method in args.methods:
        _policy(method, args)
    args.out.mkdir(parents=True, exist_ok=True)
    jobs = [{**job, "args": args} for job in _jobs(args) if job["sweep"] in args.sweeps]
    started = time.perf_counter()
    rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [pool.submit(run_job, job, args.episodes, args.seconds, args.seed)
                   for job in jobs]
        for k, future in enumerate(futures, 1):
            rows.append(future.result())
            r = rows[-1]
            print(f"[{k}/{len(jobs)}] {r['method']} {r['sweep']} R={r['robots']} "
                  f"{r['payload']} {r['mass']:g} kg {r['terrain']}: alignment "
                  f"{r['intent_alignment']:.3f}, success {r['success_rate']:.2f} "
                  f"({r['seconds']:.0f} s)", flush=True)
    earlier = args.out / "scalability.json"
    if args.merge and earlier.exists():
        kept = [r for r in json.loads(earlier.read_text())["rows"]
                if r["method"] not in args.methods]
        rows = kept + rows
        args.methods = list(dict.fromkeys([r["method"] for r in kept] + args.methods))
    with open(args.out / "scalability.csv", "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (args.out / "scalability.md").write_text(markdown(rows, args))
    (args.out / "scalability.json").write_text(json.dumps(
        {"rows": rows, "paper": PAPER, "seconds": time.perf_counter() - started,
         "episodes": args.episodes, "seed": args.seed}, indent=2, default=float))
    figures(rows, args, args.out)
    print(f"written: {args.out}/scalability.md, .csv, .json, mass.png, geometry.png "
          f"({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
