"""Issue 30's verdict on one family of files (teacher, student, estimator): every "Must show"
bar measured, each with its number and whether it holds.

    python pipelines/family_check.py --teacher T.onnx --student S.onnx --estimator E.onnx \
        --out runs/family_check

Runs, on the same seeds for every file, one step after another (a step whose output exists is
reused, so a killed check resumes):

    table2      ``paint-data eval`` of the teacher and of the student (its estimator observing)
                on the Table II seeds, ``--table2-episodes`` per mass
    teams       ``pipelines/scalability.py --methods paint_8 --sweeps mass,geometry``
    pair        two students on the long box at 8 kg (``paint-data eval --robots 2``)
    partners    ``pipelines/partners.py --methods paint_8,teacher`` (every partner)
    large_teams ``pipelines/large_teams.py --methods paint_8`` (6 and 8 robots)

A family deployed as a teacher on an estimate (``--deploy FILE``: a ``paint-data eval --config``
file naming ``policy``, ``estimator``, and optionally ``latched_estimator`` and ``env``) is
measured the same way with ``paint-data eval --config FILE`` cells instead of the student
pipelines, one process per cell, ``--workers`` side by side (a killed check keeps its cells):

    table2      the teacher (true wrench) and the family on the Table II seeds
    teams       1-4 robots x ``--masses`` on the long box; 3-4 robots x every geometry at
                16 kg
    pair        two robots on the long box at 8 kg
    partners    the family and the teacher x every partner x 2 / 4 / 8 kg x flat / rough
    large_teams 6 and 8 robots on the beam and the table at 40 / 50 / 60 kg

A gated family (a second privileged expert labelled the student's led DAgger rounds,
``StudentConfig.dagger_partner_teacher``) passes it as ``--partner-teacher``: the partner step's
teacher, the one the partner bars compare the student with (default: ``--teacher``).

then writes ``verdict.md`` and ``verdict.json``: one row per bar (:func:`verdict`). The bars
are the issue's, with today's shipped files' Table II as the reference
(:data:`SHIPPED_TEACHER_LIN`, :data:`SHIPPED_STUDENT_LIN`). Whether PAINT-8 is best among the
baselines needs them trained: ``pipelines/table2.py``, not this check.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from functools import partial
from pathlib import Path

import yaml

from paint_data.errors import ConfigError
from paint_data.provenance import file_sha256
from paint_data.threads import available_cpus
from paint_data.validation import (
    check_count,
    check_duration,
    check_input_file,
    check_options,
    parse_choices,
    parse_masses,
)

ROOT = Path(__file__).resolve().parents[1]
STEPS = ("table2", "teams", "pair", "partners", "large_teams")
EMERGENT = ("impedance-leader", "human-walker", "robot-leader")
TABLE2_MASSES = ("2", "4", "8")
SHIPPED_TEACHER_LIN = (0.072, 0.069, 0.070)  # m/s at 2 / 4 / 8 kg, issue 30
SHIPPED_STUDENT_LIN = (0.090, 0.088, 0.096)
PAPER_PAIR = {"spacing_cov": (0.09, 0.12), "payload_tilt_deg": (5.1, 7.6)}
DEPLOYED = "deployed"  # the method name of a --deploy family's rows
GEOMETRIES = ("long", "sofa", "desk", "barrel")
GEOMETRY_MASS_KG = 16.0
PARTNERS = ("scripted", *EMERGENT)
PARTNER_MASSES = "2,4,8"
PARTNER_TERRAINS = ("flat", "rough")
LARGE_TEAMS = (("beam", 6), ("beam", 8), ("table", 6), ("table", 8))
LARGE_MASSES = "40,50,60"


def commands(args) -> dict[str, list[list[str]]]:
    """Each step's commands, in order; each writes under ``args.out / step``."""
    out, py = args.out, sys.executable
    cli = [py, "-m", "paint_data.cli"]
    student = ["--policy", f"student:{args.student}", "--estimator", args.estimator,
               "--estimator-mode", "observe"]
    common = ["--episodes", str(args.episodes), "--seconds", str(args.seconds),
              "--workers", str(args.workers)]
    family = ["--student", args.student, "--estimator", args.estimator]
    files = [*family, "--teacher", args.teacher]
    partner_files = [*family, "--teacher", args.partner_teacher or args.teacher]
    seconds = ["--episode-seconds", str(args.seconds)]
    return {
        "table2": [
            [*cli, "eval", "--policy", f"teacher:{args.teacher}", "--episodes",
             str(args.table2_episodes), *seconds, "--out", str(out / "table2" / "teacher")],
            [*cli, "eval", *student, "--episodes", str(args.table2_episodes), *seconds,
             "--out", str(out / "table2" / "student")]],
        "teams": [[py, str(ROOT / "pipelines" / "scalability.py"), *files, *common,
                   "--methods", "paint_8", "--sweeps", "mass,geometry", "--masses",
                   ",".join(f"{m:g}" for m in args.masses), "--out", str(out / "teams")]],
        "pair": [[*cli, "eval", *student, "--robots", "2", "--payload", "long", "--masses", "8",
                  "--episodes", str(args.episodes), *seconds, "--out", str(out / "pair")]],
        "partners": [[py, str(ROOT / "pipelines" / "partners.py"), *partner_files, *common,
                      "--methods", "paint_8,teacher", "--out", str(out / "partners")]],
        "large_teams": [[py, str(ROOT / "pipelines" / "large_teams.py"), *files, *common,
                         "--methods", "paint_8", "--masses", "40,50,60",
                         "--out", str(out / "large_teams")]],
    }


def deploy_cells(args) -> dict[str, dict[str, list[str]]]:
    """A ``--deploy`` family's cells by step: each cell's output folder (under ``args.out``)
    and the ``paint-data eval`` command that writes its ``metrics.json`` there."""
    cli = [sys.executable, "-m", "paint_data.cli", "eval", "--threads", "1"]
    family = [*cli, "--config", str(args.deploy)]
    teacher = [*cli, "--policy", f"teacher:{args.teacher}"]
    cell = ["--episodes", str(args.episodes), "--episode-seconds", str(args.seconds)]
    masses = ",".join(f"{m:g}" for m in args.masses)
    steps = {
        "table2": {"table2/teacher": [*teacher, "--episodes", str(args.table2_episodes),
                                      "--episode-seconds", str(args.seconds)],
                   "table2/student": [*family, "--episodes", str(args.table2_episodes),
                                      "--episode-seconds", str(args.seconds)]},
        "teams": {
            **{f"teams/long_r{r}": [*family, *cell, "--robots", str(r), "--payload", "long",
                                    "--masses", masses] for r in (1, 2, 3, 4)},
            **{f"teams/{g}_r{r}_geometry": [*family, *cell, "--robots", str(r), "--payload",
                                             g, "--masses", f"{GEOMETRY_MASS_KG:g}"]
               for g in GEOMETRIES for r in (3, 4)}},
        "pair": {"pair": [*family, *cell, "--robots", "2", "--payload", "long", "--masses",
                          "8"]},
        "partners": {f"partners/{who}_{partner}_{terrain}": [
            *command, *cell, "--partner", partner, "--terrain", terrain, "--masses",
            PARTNER_MASSES] for who, command in ((DEPLOYED, family), ("teacher", teacher))
            for partner in PARTNERS for terrain in PARTNER_TERRAINS},
        "large_teams": {f"large_teams/{p}_r{r}": [*family, *cell, "--robots", str(r),
                                                  "--payload", p, "--masses", LARGE_MASSES]
                        for p, r in LARGE_TEAMS},
    }
    return {step: {folder: [*command, "--out", str(args.out / folder)]
                   for folder, command in cells.items()} for step, cells in steps.items()}


def _cell_rows(out: Path, folder: str, **fields) -> list[dict]:
    """One row per mass of a cell's ``metrics.json``: its metrics, ``mass`` (kg) and
    ``fields``."""
    data = json.loads((out / folder / "metrics.json").read_text())
    return [{**metrics, "mass": float(mass), **fields}
            for mass, metrics in data["per_mass"].items()]


def read_deploy_outputs(out: Path, args) -> dict:
    """A ``--deploy`` check's finished steps in the shapes :func:`verdict` reads."""
    cells = deploy_cells(args)
    done = {step for step, each in cells.items()
            if all((out / folder / "metrics.json").exists() for folder in each)}
    found = {}
    if "table2" in done:
        found["table2"] = [json.loads((out / f / "metrics.json").read_text())
                           for f in ("table2/teacher", "table2/student")]
    if "teams" in done:
        rows = []
        for folder in cells["teams"]:
            name = folder.split("/")[1]
            payload, robots = name.split("_")[0], int(name.split("_")[1][1:])
            sweep = "geometry" if name.endswith("_geometry") else "mass"
            rows += _cell_rows(out, folder, method=DEPLOYED, sweep=sweep, robots=robots,
                               payload=payload)
        found["teams"] = [{"rows": rows}]
    if "pair" in done:
        found["pair"] = [json.loads((out / "pair" / "metrics.json").read_text())]
    if "partners" in done:
        rows = []
        for folder in cells["partners"]:
            who, rest = folder.split("/")[1].split("_", 1)
            partner, terrain = rest.rsplit("_", 1)
            rows += _cell_rows(out, folder, method=who, partner=partner, terrain=terrain)
        found["partners"] = [rows]
    if "large_teams" in done:
        rows = []
        for folder in cells["large_teams"]:
            payload, robots = folder.split("/")[1].split("_r")
            rows += _cell_rows(out, folder, payload=payload, robots=int(robots))
        found["large_teams"] = [{"rows": rows}]
    return found


def run_deploy_steps(args) -> None:
    """Run the missing cells of the asked steps, ``args.workers`` at a time."""
    for step, cells in deploy_cells(args).items():
        missing = [command for folder, command in cells.items()
                   if step in args.steps and not (args.out / folder / "metrics.json").exists()]
        if not missing:
            continue
        print(f"{step} ... ({len(missing)} cells)", flush=True)
        with ThreadPoolExecutor(args.workers) as pool:
            results = list(pool.map(lambda c: subprocess.run(c, cwd=ROOT, capture_output=True,
                                                             text=True), missing))
        for command, result in zip(missing, results):
            if result.returncode:
                sys.exit(f"{step} failed (exit {result.returncode}): {' '.join(command)}\n"
                         f"{result.stderr[-2000:]}")


OUTPUTS = {"table2": ("table2/teacher/metrics.json", "table2/student/metrics.json"),
           "teams": ("teams/scalability.json",), "pair": ("pair/metrics.json",),
           "partners": ("partners/matrix.json",), "large_teams": ("large_teams/large_teams.json",)}


def read_outputs(out: Path) -> dict:
    """The steps' outputs that exist in ``out``, by step (missing steps left out)."""
    found = {}
    for step, paths in OUTPUTS.items():
        if all((out / p).exists() for p in paths):
            found[step] = [json.loads((out / p).read_text()) for p in paths]
    return found


def _bar(name: str, measured, bar: str, holds: bool | None) -> dict:
    return {"bar": name, "measured": measured, "required": bar, "holds": holds}


def _mean(rows: list[dict], metric: str) -> float:
    values = [r[metric] for r in rows if r.get(metric) is not None and r[metric] == r[metric]]
    return sum(values) / len(values) if values else float("nan")


def _table2_bars(teacher: dict, student: dict) -> list[dict]:
    t, s = teacher["per_mass"], student["per_mass"]
    masses = [m for m in TABLE2_MASSES if m in t and m in s]
    f = "{:.3f}".format
    bars = []
    for who, per_mass, shipped in (("teacher", t, SHIPPED_TEACHER_LIN),
                                   ("student", s, SHIPPED_STUDENT_LIN)):
        lin = [per_mass[m]["lin_tracking_error"] for m in masses]
        bar = [1.1 * shipped[TABLE2_MASSES.index(m)] for m in masses]
        bars.append(_bar(f"Table II: {who} linear tracking ≤ 1.1× today's shipped {who}",
                         " / ".join(map(f, lin)), " / ".join(map(f, bar)),
                         all(v <= b for v, b in zip(lin, bar))))
    tilt = [t[m]["payload_tilt_deg"] for m in masses]
    falls = [max(t[m]["fall_rate"], s[m]["fall_rate"]) for m in masses]
    return bars + [
        _bar("Table II: teacher tilt ≤ 5°", " / ".join(f"{v:.1f}" for v in tilt), "≤ 5.0",
             all(v <= 5.0 for v in tilt)),
        _bar("Table II: no falls (teacher and student)", " / ".join(map(f, falls)), "0",
             all(v == 0 for v in falls)),
    ]


def _at_least(name: str, cells: list[dict], metric: str, floor: float, label) -> dict:
    """The bar "``metric`` ≥ ``floor`` in every cell" (False when there is no cell); each
    cell shown as ``label(cell)`` and its value."""
    return _bar(name, ", ".join(f"{label(r)} {r[metric]:.2f}" for r in cells), f"≥ {floor:.2f}",
                bool(cells) and all(r[metric] >= floor for r in cells))


def _team_bars(data: dict, method: str = "paint_8") -> list[dict]:
    rows = [r for r in data["rows"] if r["method"] == method]
    mass = sorted((r for r in rows if r["sweep"] == "mass"),
                  key=lambda r: (r["robots"], r["mass"]))
    shapes = sorted((r for r in rows if r["sweep"] == "geometry" and r["robots"] in (3, 4)),
                    key=lambda r: (r["payload"], r["robots"]))
    big = [r for r in mass if r["robots"] in (3, 4)]
    pairs = [r for r in mass if r["robots"] == 2 and r["mass"] <= 20.0]
    one = [r for r in mass if r["robots"] == 1]

    def in_mass(r):
        return f"R{r['robots']} {r['mass']:g} kg"

    share = {k: _mean([r for r in mass if r["robots"] == k], "internal_force_share")
             for k in sorted({r["robots"] for r in mass if r["robots"] > 1})}
    return [
        _at_least("teams of 3-4, long box, 12-28 kg: alignment ≥ 0.70", big,
                  "intent_alignment", 0.70, in_mass),
        _at_least("teams of 3-4, long box, 12-28 kg: success ≥ 0.95", big, "success_rate",
                  0.95, in_mass),
        _at_least("teams of 2 up to 20 kg: alignment ≥ 0.65", pairs, "intent_alignment", 0.65,
                  in_mass),
        _bar("one robot degrades with mass (the paper: 0.63 → 0.25)",
             ", ".join(f"{in_mass(r)} {r['intent_alignment']:.2f}" for r in one),
             "lightest > heaviest",
             one[-1]["intent_alignment"] < one[0]["intent_alignment"] if len(one) > 1
             else None),
        _at_least("every geometry, 3-4 robots: alignment ≥ 0.65", shapes, "intent_alignment",
                  0.65, lambda r: f"{r['payload']} R{r['robots']}"),
        _bar("internal force share, teams (reported)",
             ", ".join(f"R{k} {v:.2f}" for k, v in share.items()), "—", None),
    ]


def _pair_bars(data: dict) -> list[dict]:
    cell = next(iter(data["per_mass"].values()))
    return [_bar(f"two robots, long box, 8 kg: {name} (reported; the paper {low:g}-{high:g})",
                 f"{cell.get(name, float('nan')):.3f}", f"{low:g}-{high:g} (real robots)", None)
            for name, (low, high) in PAPER_PAIR.items()]


def _partner_bars(rows: list[dict], method: str = "paint_8") -> list[dict]:
    def mean(who, partner, metric):
        return _mean([r for r in rows if r["method"] == who and r["partner"] == partner],
                     metric)

    scripted_error = mean(method, "scripted", "force_est_error")
    bars = []
    for partner in EMERGENT:
        error = mean(method, partner, "force_est_error")
        bars.append(_bar(f"{partner}: student's online force error ≤ 1.3× with scripted",
                         f"{error:.2f} N ({error / scripted_error:.2f}×)",
                         f"≤ {1.3 * scripted_error:.2f} N", error <= 1.3 * scripted_error))
        for metric, factor, unit in (("lin_tracking_error", 1.3, "m/s"),
                                     ("leader_force_mean_n", 1.1, "N")):
            mine, teacher = mean(method, partner, metric), mean("teacher", partner, metric)
            bars.append(_bar(f"{partner}: student {metric} ≤ {factor}× the teacher's",
                             f"{mine:.3f} {unit} ({mine / teacher:.2f}×)",
                             f"≤ {factor * teacher:.3f} {unit}", mine <= factor * teacher))
    return bars


def _large_team_bars(data: dict) -> list[dict]:
    bars = []
    for payload, robots in sorted({(r["payload"], r["robots"]) for r in data["rows"]}):
        cells = sorted((r for r in data["rows"] if (r["payload"], r["robots"]) == (
            payload, robots)), key=lambda r: r["mass"])

        def joined(metric, digits=2, chosen=cells):
            return " / ".join(f"{r[metric]:.{digits}f}" for r in chosen)

        bars.append(_bar(
            f"{payload}, {robots} robots, {joined('mass', 0)} kg (reported)",
            f"alignment {joined('intent_alignment')}, success {joined('success_rate')}, tilt "
            f"{joined('payload_tilt_deg', 1)}°, spacing CoV {joined('spacing_cov', 3)}", "—",
            None))
    return bars


def verdict(outputs: dict, method: str = "paint_8") -> list[dict]:
    """Issue 30's bars for the steps in ``outputs`` (:func:`read_outputs`): each row's
    ``holds`` is True / False, or None for a number the issue asks to report beside;
    ``method`` names the family's rows (:data:`DEPLOYED` for a ``--deploy`` family)."""
    bars = []
    if "table2" in outputs:
        bars += _table2_bars(*outputs["table2"])
    if "teams" in outputs:
        bars += _team_bars(outputs["teams"][0], method)
    if "pair" in outputs:
        bars += _pair_bars(outputs["pair"][0])
    if "partners" in outputs:
        bars += _partner_bars(outputs["partners"][0], method)
    if "large_teams" in outputs:
        bars += _large_team_bars(outputs["large_teams"][0])
    return bars


def markdown(bars: list[dict], args) -> str:
    mark = {True: "yes", False: "**no**", None: "—"}
    family = f"deployed as `{args.deploy}` ({args.deployed})" if args.deploy \
        else f"student `{args.student}`, estimator `{args.estimator}`"
    lines = ["# Issue 30: the family's verdict", "",
             f"Teacher `{args.teacher}`"
             + (f" (with the partners: `{args.partner_teacher}`)" if args.partner_teacher
                else "") + f", {family}"
             f"; {args.episodes} episodes per team / partner cell, {args.table2_episodes} per "
             f"Table II mass, {args.seconds:g} s, the same seeds for every file. "
             f"{sum(b['holds'] is True for b in bars)} of "
             f"{sum(b['holds'] is not None for b in bars)} bars hold.", "",
             "| bar | measured | required | holds |", "|---|---|---|---|"]
    lines += [f"| {b['bar']} | {b['measured']} | {b['required']} | {mark[b['holds']]} |"
              for b in bars]
    return "\n".join(lines) + "\n"


def _parse(parser: argparse.ArgumentParser) -> argparse.Namespace:
    """The options, or one line naming the bad value and exit 2."""
    args = parser.parse_args()
    try:
        args.masses = parse_masses(args.masses, "--masses")
    except ConfigError as error:
        parser.error(str(error))
    try:
        args.steps = parse_choices(args.steps, "--steps", STEPS)
    except ConfigError as error:
        parser.error(str(error))
    checks = (("--episodes", partial(check_count, args.episodes, "episodes")),
              ("--table2-episodes", partial(check_count, args.table2_episodes, "episodes")),
              ("--workers", partial(check_count, args.workers, "workers")),
              ("--seconds", partial(check_duration, args.seconds, "seconds")),
              *((f"--{name.replace('_', '-')}",
                 partial(check_input_file, getattr(args, name), "file"))
                for name in ("student", "estimator", "teacher", "partner_teacher", "deploy")
                if getattr(args, name) is not None))
    check_options(checks, parser.error)
    args.deployed = None
    if args.deploy is not None:
        try:
            args.deployed = _deployed_files(args.deploy)  # read once, used by the claim
        except ConfigError as error:
            parser.error(str(error))
    return args


def _deployed_files(path) -> dict[str, str]:
    """What a ``--deploy`` file names: ``policy`` (its file) and ``estimator``, and
    ``latched_estimator`` where given; ConfigError naming what is missing."""
    try:
        data = yaml.safe_load(Path(path).read_text()) or {}
    except yaml.YAMLError as error:
        raise ConfigError(f"--deploy {path} is not YAML: {str(error).splitlines()[0]}") from None
    if not isinstance(data, dict) or not data.get("policy") or not data.get("estimator"):
        raise ConfigError(f"--deploy {path} must name a policy and an estimator (an eval "
                          "--config: policy: teacher:FILE, estimator: FILE)")
    files = {"policy": str(data["policy"]).partition(":")[2] or str(data["policy"]),
             "estimator": str(data["estimator"])}
    if data.get("latched_estimator"):
        files["latched_estimator"] = str(data["latched_estimator"])
    return files


def _claim(args) -> None:
    """Record in ``args.out`` what its outputs measure (the files' hashes, the budgets); exit 2
    when it already holds a check of other files or budgets, whose outputs would be reused."""
    if args.deploy:
        paths = {"teacher": args.teacher, "deploy": str(args.deploy),
                 **args.deployed}
    else:
        paths = {name: getattr(args, name) for name in ("teacher", "student", "estimator") + (
            ("partner_teacher",) if args.partner_teacher else ())}
    def located(path):  # a deploy file's paths are read from the repository root
        return path if Path(path).is_absolute() or Path(path).is_file() else ROOT / path

    record = {name: file_sha256(located(path)) if Path(located(path)).is_file() else path
              for name, path in paths.items()}  # analytic:H names no file
    record.update(episodes=args.episodes, table2_episodes=args.table2_episodes,
                  seconds=args.seconds, masses=args.masses, paths=paths)
    path = args.out / "check.json"
    if path.exists():
        earlier = json.loads(path.read_text())
        changed = [k for k in record if k != "paths" and earlier.get(k) != record[k]]
        if changed:
            was = earlier.get("paths", {}).get(changed[0], earlier.get(changed[0]))
            sys.stderr.write(f"error: {args.out} holds a check with another {changed[0]} "
                             f"({was}); choose another --out\n")
            sys.exit(2)
    path.write_text(json.dumps(record, indent=2))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--teacher", default="artifacts/teacher/teacher.onnx")
    parser.add_argument("--student", default="artifacts/student/student.onnx")
    parser.add_argument("--estimator", default="artifacts/estimator/estimator.onnx")
    parser.add_argument("--partner-teacher", default=None,
                        help="the teacher of the partner step, which the partner bars compare "
                             "the student with (a gated family's partner expert; default: "
                             "--teacher)")
    parser.add_argument("--deploy", type=Path, default=None,
                        help="a family deployed as a teacher on an estimate: a paint-data "
                             "eval --config file naming policy, estimator (and "
                             "latched_estimator, env); replaces --student / --estimator")
    parser.add_argument("--steps", default=",".join(STEPS),
                        help="comma-separated, from " + ", ".join(STEPS))
    parser.add_argument("--episodes", type=int, default=16,
                        help="episodes per team and partner cell")
    parser.add_argument("--table2-episodes", type=int, default=64,
                        help="episodes per Table II mass")
    parser.add_argument("--seconds", type=float, default=20.0, help="episode length (s)")
    parser.add_argument("--masses", default="12,16,20,24,28",
                        help="the team sweep's payload masses (kg)")
    parser.add_argument("--workers", type=int, default=available_cpus(),
                        help="cells evaluated side by side (one core each)")
    parser.add_argument("--out", type=Path, default=Path("runs/family_check"))
    args = _parse(parser)
    args.out.mkdir(parents=True, exist_ok=True)
    _claim(args)
    started = time.perf_counter()
    if args.deploy:
        run_deploy_steps(args)
        outputs, method = read_deploy_outputs(args.out, args), DEPLOYED
    else:
        done = read_outputs(args.out)
        for step, step_commands in commands(args).items():
            if step not in args.steps or step in done:
                continue
            print(f"{step} ...", flush=True)
            for command in step_commands:
                result = subprocess.run(command, cwd=ROOT)
                if result.returncode:
                    sys.exit(f"{step} failed (exit {result.returncode}): {' '.join(command)}")
        outputs, method = read_outputs(args.out), "paint_8"
    bars = verdict({k: v for k, v in outputs.items() if k in args.steps}, method)
    (args.out / "verdict.json").write_text(json.dumps(bars, indent=2))
    (args.out / "verdict.md").write_text(markdown(bars, args))
    print(markdown(bars, args))
    print(f"written: {args.out}/verdict.md, .json ({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
