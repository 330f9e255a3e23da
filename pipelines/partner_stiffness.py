"""How stiff a partner the single-robot weights stay stable with (issue 30): an emergent
leader's impedance scaled up toward what a teammate is through a stiff grasp.

    python pipelines/partner_stiffness.py --out runs/partner_stiffness

A teammate holding the same payload pushes back like a spring: through the default grasp it
is the arm's own stiffness at the grip, about 1,650 N/m along the heading
(``grasp_stiffness.md`` of :mod:`pipelines.grasp_sensitivity`). The partner models lead
through 30-150 N/m (:mod:`paint_data.sim.leaders`). This sweep multiplies a leader's
stiffness and damping ranges by each ``--scales`` value (``LeaderConfig.stiffness_scale``)
and evaluates every ``--methods`` entry on the same seeds at ``--mass``: the teacher (acting
on the true wrench), the shipped student (its estimator observing, so its online error is
reported), the admittance law v = F / 40 on the true wrench, and the Damped Arm. Writes
``partner_stiffness.csv``, ``partner_stiffness.md`` and ``partner_stiffness.png``.
"""

from __future__ import annotations

import argparse
import csv
from functools import partial
from pathlib import Path

from paint_data.errors import ConfigError
from paint_data.eval.evaluate import evaluate
from paint_data.sim.env_config import EnvConfig
from paint_data.sim.leaders import LEADERS, LeaderConfig, leader_stiffness_range
from paint_data.validation import check_input_file, check_mass, check_options, parse_numbers

METRICS = ("lin_tracking_error", "intent_alignment", "base_alignment", "leader_force_mean_n",
           "leader_force_p95_n", "path_deviation_m", "fall_rate", "payload_tilt_deg",
           "force_est_error")
METHODS = ("teacher", "paint_8", "admittance", "damped_arm")


def _policy(method: str, args) -> tuple[str, str | None, str]:
    """(policy, estimator file or None, estimator mode) of ``method``."""
    return {"teacher": (f"teacher:{args.teacher}", None, "drive"),
            "paint_8": (f"student:{args.student}", args.estimator, "observe"),
            "admittance": ("admittance", None, "drive"),
            "damped_arm": ("damped-arm", None, "drive")}[method]


def run(args) -> list[dict]:
    rows = []
    for scale in args.scales:
        low, high = leader_stiffness_range(args.partner, scale)
        base = EnvConfig(leader=LeaderConfig(kind=args.partner, stiffness_scale=scale),
                         episode_seconds=args.seconds, nthread=1)
        for method in args.methods:
            policy, estimator, mode = _policy(method, args)
            result = evaluate(policy, base, masses=[args.mass], episodes=args.episodes,
                              seed=args.seed, estimator=estimator, estimator_mode=mode,
                              clip=False, report_partner=True)
            metrics = next(iter(result["per_mass"].values()))
            errors = next(iter(result["per_mass_se"].values()))
            row = {"partner": args.partner, "scale": scale, "stiffness_low_N_per_m": low,
                   "stiffness_high_N_per_m": high, "method": method}
            for name in METRICS:
                row[name] = metrics.get(name, float("nan"))
                row[f"{name}_se"] = errors.get(name, float("nan"))
            rows.append(row)
            print(f"x{scale:g} ({low:.0f}-{high:.0f} N/m) {method}: tracking "
                  f"{row['lin_tracking_error']:.3f} m/s, leader force "
                  f"{row['leader_force_mean_n']:.1f} N, falls {row['fall_rate']:.2f}",
                  flush=True)
    return rows


def _cell(row: dict, name: str) -> str:
    value, se = row[name], row[f"{name}_se"]
    if value != value:
        return "—"
    digits = 1 if name.startswith("leader_") or name == "payload_tilt_deg" else 3
    return f"{value:.{digits}f} ± {se:.{digits}f}"


def markdown(rows: list[dict], args) -> str:
    shown = ("lin_tracking_error", "intent_alignment", "leader_force_mean_n",
             "leader_force_p95_n", "fall_rate", "payload_tilt_deg", "force_est_error")
    lines = [f"{args.partner}, {args.mass:g} kg, flat, {args.episodes} episodes of "
             f"{args.seconds:g} s per cell (seed {args.seed}, the same for every cell); ± one "
             "standard error over episodes. Stiffness: the leader's planar spring (N/m).", "",
             "| scale | stiffness (N/m) | method | " + " | ".join(shown) + " |",
             "|---" * (3 + len(shown)) + "|"]
    for row in rows:
        lines.append(f"| {row['scale']:g} | {row['stiffness_low_N_per_m']:.0f}-"
                     f"{row['stiffness_high_N_per_m']:.0f} | {row['method']} | "
                     + " | ".join(_cell(row, name) for name in shown) + " |")
    return "\n".join(lines) + "\n"


def figure(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for method in dict.fromkeys(r["method"] for r in rows):
        mine = [r for r in rows if r["method"] == method]
        middle = [(r["stiffness_low_N_per_m"] + r["stiffness_high_N_per_m"]) / 2 for r in mine]
        for axis, name, label in ((axes[0], "lin_tracking_error", "linear tracking error (m/s)"),
                                  (axes[1], "leader_force_mean_n", "leader's mean force (N)")):
            axis.errorbar(middle, [r[name] for r in mine], [r[f"{name}_se"] for r in mine],
                          marker="o", label=method, capsize=2)
            axis.set_xscale("log")
            axis.set_xlabel("leader stiffness, middle of its range (N/m)")
            axis.set_ylabel(label)
    axes[0].legend()
    fig.suptitle(f"{rows[0]['partner']}: stiffer partners")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scales", default="1,2,4,8,16,32",
                        help="factors on the leader's stiffness and damping, comma-separated")
    parser.add_argument("--partner", default="impedance-leader",
                        help="an emergent leader: " + ", ".join(LEADERS[1:]))
    parser.add_argument("--methods", default=",".join(METHODS),
                        help="comma-separated, from " + ", ".join(METHODS))
    parser.add_argument("--mass", type=float, default=4.0, help="payload mass (kg)")
    parser.add_argument("--episodes", type=int, default=16, help="episodes per cell")
    parser.add_argument("--seconds", type=float, default=20.0, help="episode length (s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--student", default="artifacts/student/student.onnx")
    parser.add_argument("--estimator", default="artifacts/estimator/estimator.onnx")
    parser.add_argument("--teacher", default="artifacts/teacher/teacher.onnx")
    parser.add_argument("--out", type=Path, default=Path("runs/partner_stiffness"))
    args = parser.parse_args()
    try:
        args.scales = parse_numbers(args.scales, "--scales")
    except ConfigError as error:
        parser.error(str(error))
    args.methods = args.methods.split(",")
    unknown = [m for m in args.methods if m not in METHODS]
    if unknown:
        parser.error(f"--methods: unknown {unknown[0]!r}; choose from {', '.join(METHODS)}")
    if args.partner not in LEADERS[1:]:
        parser.error(f"--partner: {args.partner!r} is not an emergent leader; choose "
                     + ", ".join(LEADERS[1:]))
    checks = (("--scales", lambda: [LeaderConfig(kind=args.partner, stiffness_scale=scale)
                                    for scale in args.scales]),
              ("--mass", lambda: check_mass(args.mass, "payload mass")),
              ("--episodes", lambda: EnvConfig(num_envs=args.episodes)),
              ("--seconds", lambda: EnvConfig(episode_seconds=args.seconds)),
              *((f"--{name}", partial(check_input_file, getattr(args, name), "policy file"))
                for name in ("student", "estimator", "teacher")))
    check_options(checks, parser.error)
    rows = run(args)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "partner_stiffness.csv", "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (args.out / "partner_stiffness.md").write_text(markdown(rows, args))
    figure(rows, args.out / "partner_stiffness.png")
    print(f"written: {args.out}/partner_stiffness.md, .csv, .png")


if __name__ == "__main__":
    main()
