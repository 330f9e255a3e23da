"""Teams beyond the paper's four (issue 30): six and eight robots on the same single-robot
weights, on payloads large enough for them.

    python pipelines/large_teams.py --out runs/large_teams

decPLM runs 2-10 decentralised robots; the paper stops at four. Here R in ``--robots``
(default 6, 8) robots carry the ``beam`` (3.0 x 0.3 m, bases 1.0 m apart along its sides, 0.93 m
for eight) and the ``table`` (2.4 x 1.2 m: three per side, and for eight the two -x corners as
on the desk) at each ``--masses`` value (default 40, 50, 60 kg: 5-10 kg a robot, the load of
the paper's teams of 3-4 at 20-28 kg), flat ground, the leader at the +x end's handle. Every
robot runs its own copy of the same weights on its own observation (zero-shot). Methods and
cells are :mod:`scalability`'s (``run_job``: the PAINT-8 student with its estimator observing,
the teacher on each robot's received wrench, the teacher on the leader's intent expressed at
its own grasp (an oracle no robot can sense: what the physics allows), the Damped Arm), on the
same episode seeds.
``paint-data layouts`` draws the grasp points. Writes ``large_teams.csv``, ``large_teams.md``
and ``large_teams.json``.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

from scalability import run_job

from paint_data.errors import ConfigError
from paint_data.sim.env_config import EnvConfig
from paint_data.sim.scene import GRASP_LAYOUTS, check_grasp_time_constant
from paint_data.threads import available_cpus
from paint_data.validation import (
    check_count,
    check_input_file,
    check_options,
    parse_masses,
    parse_numbers,
)

PAYLOADS = ("beam", "table")
METHODS = ("paint_8", "teacher", "teacher_leader", "damped_arm")
SHOWN = ("intent_alignment", "success_rate", "payload_tilt_deg", "spacing_cov",
         "internal_force_share", "fall_rate", "lin_tracking_error", "force_est_error")
DIGITS = {"payload_tilt_deg": 1, "internal_force_share": 2}  # printed digits; 3 otherwise


def jobs(args) -> list[dict]:
    """One cell per (method, payload, team size, mass), in that order."""
    return [dict(method=method, sweep="large", robots=robots, payload=payload, mass=mass,
                 terrain="flat", args=args)
            for method in args.methods for payload in args.payloads for robots in args.robots
            for mass in args.masses if robots in GRASP_LAYOUTS[payload]]


def _cell(row: dict, name: str) -> str:
    value, se = row[name], row[f"{name}_se"]
    if value != value:
        return "—"
    digits = DIGITS.get(name, 3)
    return f"{value:.{digits}f}" + (f" ± {se:.{digits}f}" if se == se else "")


def markdown(rows: list[dict], args) -> str:
    lines = [f"# Teams of {', '.join(map(str, args.robots))} robots (the same single-robot "
             "weights)", "",
             f"{args.episodes} episodes of {args.seconds:g} s per cell (ramp-hold-ramp, seed "
             f"{args.seed}, the same for every cell), flat ground, grasp weld time constant "
             f"{args.grasp_time_constant:g} s; ± one standard error over episodes. Intent "
             "alignment is the paper's cos(F_leader, v_ee) averaged over robots; success: the "
             "share of episodes that ran to their end (no fall, drop or instability).", "",
             "| method | payload | robots | mass (kg) | " + " | ".join(SHOWN) + " |",
             "|---" * (4 + len(SHOWN)) + "|"]
    for row in rows:
        lines.append(f"| {row['method']} | {row['payload']} | {row['robots']} | "
                     f"{row['mass']:g} | " + " | ".join(_cell(row, name) for name in SHOWN)
                     + " |")
    return "\n".join(lines) + "\n"


def _parse(parser: argparse.ArgumentParser) -> argparse.Namespace:
    """The options, or one line naming the bad value and exit 2."""
    args = parser.parse_args()
    try:
        args.masses = parse_masses(args.masses, "--masses")
        args.robots = parse_numbers(args.robots, "--robots", int)
    except ConfigError as error:
        parser.error(str(error))
    held = sorted(set().union(*(GRASP_LAYOUTS[p] for p in PAYLOADS)))
    if not set(args.robots) <= set(held):
        parser.error(f"--robots: {args.robots}: the beam and table hold teams of "
                     + ", ".join(map(str, held)))
    for option, allowed in (("methods", METHODS), ("payloads", PAYLOADS)):
        values = [v for v in getattr(args, option).split(",") if v]
        unknown = [v for v in values if v not in allowed] or ([] if values else [""])
        if unknown:
            parser.error(f"--{option}: unknown {unknown[0]!r}; choose from {', '.join(allowed)}")
        setattr(args, option, values)
    checks = (("--episodes", lambda: EnvConfig(num_envs=args.episodes)),
              ("--seconds", lambda: EnvConfig(episode_seconds=args.seconds)),
              ("--grasp-time-constant", lambda: check_grasp_time_constant(
                  args.grasp_time_constant)),
              ("--workers", lambda: check_count(args.workers, "workers")),
              *((f"--{name}", partial(check_input_file, getattr(args, name), "policy file"))
                for name in ("student", "estimator", "teacher")))
    check_options(checks, parser.error)
    return args


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robots", default="6,8", help="team sizes, comma-separated (6, 8)")
    parser.add_argument("--payloads", default=",".join(PAYLOADS),
                        help="comma-separated, from " + ", ".join(PAYLOADS))
    parser.add_argument("--masses", default="40,50,60", help="payload masses (kg)")
    parser.add_argument("--methods", default=",".join(METHODS),
                        help="comma-separated, from " + ", ".join(METHODS))
    parser.add_argument("--episodes", type=int, default=16, help="episodes per cell")
    parser.add_argument("--seconds", type=float, default=20.0, help="episode length (s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--grasp-time-constant", type=float, default=0.02,
                        help="grasp weld time constant (s): 0.02 rigid (the default physics)")
    parser.add_argument("--student", default="artifacts/student/student.onnx")
    parser.add_argument("--estimator", default="artifacts/estimator/estimator.onnx")
    parser.add_argument("--teacher", default="artifacts/teacher/teacher.onnx")
    parser.add_argument("--workers", type=int, default=available_cpus(),
                        help="cells evaluated side by side (one core each)")
    parser.add_argument("--out", type=Path, default=Path("runs/large_teams"))
    args = _parse(parser)
    cells = jobs(args)
    started = time.perf_counter()
    rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [pool.submit(run_job, cell, args.episodes, args.seconds, args.seed)
                   for cell in cells]
        for k, future in enumerate(futures, 1):
            rows.append(row := future.result())
            print(f"[{k}/{len(cells)}] {row['method']} {row['payload']} R={row['robots']} "
                  f"{row['mass']:g} kg: alignment {row['intent_alignment']:.3f}, success "
                  f"{row['success_rate']:.2f}, tilt {row['payload_tilt_deg']:.1f}° "
                  f"({row['seconds']:.0f} s)", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "large_teams.csv", "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (args.out / "large_teams.md").write_text(markdown(rows, args))
    (args.out / "large_teams.json").write_text(json.dumps(
        {"rows": rows, "seconds": time.perf_counter() - started, "episodes": args.episodes,
         "seed": args.seed, "grasp_time_constant_s": args.grasp_time_constant},
        indent=2, default=float))
    print(f"written: {args.out}/large_teams.md, .csv, .json "
          f"({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
