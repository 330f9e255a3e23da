"""Results as data: each reproduction stage's outputs summed up as one small JSON file, and
the docs' results pages generated from those files.

``results/<stage>.json`` (:func:`write_stage_results`) holds ``stage``, ``profile``, ``key``
(the stage's cache key), ``seconds``, ``commit`` and ``results``: the numbers the pages print,
nothing else (NaN written as null). :func:`write_pages` turns a ``results/`` folder into
``docs/results/*.md`` and the README's headline table; ``tests/test_results_pages.py`` checks
the committed pages are what the committed results generate.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable
from functools import partial
from pathlib import Path

from paint_data.errors import ConfigError
from paint_data.provenance import file_sha256, git_commit

__all__ = ["summarise", "write_stage_results", "write_pages", "render_pages", "read_results",
           "HEADLINE_BEGIN", "HEADLINE_END", "headline_table"]

TABLE2_METRICS = ("lin_tracking_error", "ang_tracking_error", "force_est_error",
                  "torque_est_error", "ee_force", "ee_torque", "intent_alignment",
                  "alignment_ceiling", "base_alignment", "fall_rate", "payload_tilt_deg")
TEAM_METRICS = ("intent_alignment", "success_rate", "payload_tilt_deg", "spacing_cov",
                "internal_force_share", "lin_tracking_error", "force_est_error")
PARTNER_METRICS = ("lin_tracking_error", "ang_tracking_error", "intent_alignment",
                   "payload_tilt_deg", "fall_rate", "leader_force_mean_n", "force_est_error")
MIXED_METRICS = ("intent_alignment", "spacing_cov", "payload_tilt_deg", "success_rate",
                 "fall_rate", "carrying_speed_p50_m_s")
HEADLINE_BEGIN = "<!-- generated from results/table2.json by paint-data results-pages -->"
HEADLINE_END = "<!-- end of generated table -->"


def _clean(value):
    """``value`` with floats rounded to 4 significant decimals and NaN / inf as None."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, float):
        return None if not math.isfinite(value) else float(f"{value:.6g}")
    return value


def _json(path: Path):
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path} is missing: the stage did not write its results") from None


def _per_mass(result: dict, metrics=TABLE2_METRICS) -> dict:
    return {"per_mass": {m: {k: v[k] for k in metrics if k in v}
                         for m, v in result["per_mass"].items()},
            "per_mass_se": {m: {k: v[k] for k in metrics if k in v}
                            for m, v in result.get("per_mass_se", {}).items()}}


def _table2(folder: Path) -> dict:
    results = _json(folder / "table2.json")["results"]
    return {"methods": {name: _per_mass(row) for name, row in results.items()}}


def _dataset(folder: Path) -> dict:
    info = _json(folder / "data" / "meta" / "info.json")
    return {"episodes": info["total_episodes"], "frames": info["total_frames"]}


def _rows(rows: list[dict], keys: tuple[str, ...], metrics: tuple[str, ...]) -> list[dict]:
    return [{**{k: r[k] for k in keys if k in r},
             **{m: r.get(m) for m in metrics},
             **{f"{m}_se": r.get(f"{m}_se") for m in metrics if f"{m}_se" in r}} for r in rows]


def _embodiments(folder: Path) -> dict:
    with open(folder / "embodiments.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))

    def mae(row: dict, key: str) -> float | None:  # None: no held-out frame in the slice
        return float(row[key]) if int(row["frames"]) else None

    return {"rows": [{"embodiment": r["embodiment"], "method": r["method"],
                      "history": int(r["history"]), "slice": r["slice"],
                      "frames": int(r["frames"]), "force_mae_n": mae(r, "force_mae_n"),
                      "torque_mae_nm": mae(r, "torque_mae_nm")} for r in rows]}


def _teacher(folder: Path) -> dict:
    return {"sha256": file_sha256(folder / "teacher.onnx")}


SUMMARISERS: dict[str, Callable[[Path], dict]] = {
    "teacher": _teacher,
    "teacher_eval": lambda f: _per_mass(_json(f / "metrics.json")),
    "dataset": _dataset, "test_dataset": _dataset, "legs_dataset": _dataset,
    "table2": _table2, "legs_table2": _table2,
    "estimator_ablation": lambda f: {"rows": _rows(
        _json(f / "ablation.json")["rows"], ("method", "history", "slice"),
        ("force_mae_n", "torque_mae_nm"))},
    "embodiment_estimators": _embodiments,
    "saliency": lambda f: {k: _json(f / "saliency.json")[k] for k in ("dominant", "lags")},
    "scalability": lambda f: {"rows": _rows(
        _json(f / "scalability.json")["rows"],
        ("method", "sweep", "robots", "payload", "mass", "terrain"), TEAM_METRICS)},
    "large_teams": lambda f: {"rows": _rows(
        _json(f / "large_teams.json")["rows"], ("method", "robots", "payload", "mass"),
        TEAM_METRICS)},
    "partners": lambda f: {"rows": _rows(_json(f / "matrix.json"),
                                         ("method", "partner", "mass", "terrain"),
                                         PARTNER_METRICS),
                           "estimators": _json(f / "estimators.json")},
    "mixed_team": lambda f: {"rows": [
        {"team": r["team"], "grasp_s": r["grasp_s"],
         **{m: r["metrics"].get(m) for m in MIXED_METRICS},
         **{f"{m}_se": r["se"].get(m) for m in MIXED_METRICS if m in r["se"]}}
        for r in _json(f / "mixed_team.json")]},
    "videos": lambda f: {"files": sorted(str(p.relative_to(f)) for p in
                                         (f / "render").glob("*.mp4"))},
}


def summarise(stage: str, folder: str | Path) -> dict:
    """The results of ``stage`` read from its directory ``folder``."""
    if stage not in SUMMARISERS:
        raise ConfigError(f"no results summary for stage {stage!r}")
    return _clean(SUMMARISERS[stage](Path(folder)))


def write_stage_results(stage: str, folder: str | Path, results: str | Path,
                        profile: str, seconds: float | None = None) -> Path:
    """Write ``results/<stage>.json`` from the stage directory ``folder`` (whose
    ``stage.json``, if written yet, gives the key and seconds; ``seconds``, if given, is the
    wall time of a stage that has just finished, before its ``stage.json`` exists)."""
    folder, results = Path(folder), Path(results)
    record = {}
    for name in ("stage.json", ".pending.json"):
        if (folder / name).exists():
            record = json.loads((folder / name).read_text())
            break
    data = {"stage": stage, "profile": profile, "key": record.get("key"),
            "seconds": record.get("seconds") if seconds is None else seconds,
            "commit": record.get("commit") or git_commit(),
            "results": summarise(stage, folder)}
    results.mkdir(parents=True, exist_ok=True)
    path = results / f"{stage}.json"
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=False) + "\n")
    tmp.replace(path)
    return path


# ------------------------------------------------------------------ pages
def _mean_of(rows: list[dict], name: str, digits: int) -> str:
    """The mean of ``name`` over the rows that have it, printed; — when none has."""
    values = [r[name] for r in rows if r.get(name) is not None]
    return _f(sum(values) / len(values), digits) if values else "—"


def _f(value, digits: int = 3) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def _source(data: dict) -> str:
    seconds = data.get("seconds")
    took = f", {seconds / 60:.1f} min on 2 cores" if seconds else ""
    commit = (data.get("commit") or "unknown")[:10]
    return (f"*`results/{data['stage']}.json`: profile `{data['profile']}`, stage key "
            f"`{data['key']}`, commit `{commit}`{took}.*")


def _table2_page(data: dict, title: str, paper: bool) -> list[str]:
    from paint_data.eval.paper import PAPER_METHOD_NAMES, PAPER_TABLE2

    methods = data["results"]["methods"]
    masses = list(next(iter(methods.values()))["per_mass"])
    lines = [f"## {title}", "", _source(data), "",
             f"Each cell: {' / '.join(masses)} kg" + (" (the paper's in brackets)" if paper
                                                       else "") + ".", "",
             "| metric | " + " | ".join(PAPER_METHOD_NAMES.get(m, m) for m in methods) + " |",
             "|---" * (len(methods) + 1) + "|"]
    for metric in TABLE2_METRICS:
        cells = []
        for method, row in methods.items():
            ours = " / ".join(_f(row["per_mass"][m].get(metric)) for m in masses)
            theirs = PAPER_TABLE2.get(method, {}).get(metric) if paper else None
            if theirs and any(v is not None for v in theirs):
                ours += " (" + " / ".join(_f(v) for v in theirs) + ")"
            cells.append(ours)
        lines.append(f"| {metric} | " + " | ".join(cells) + " |")
    return lines + [""]


def headline_table(data: dict) -> str:
    """The README's headline: linear and angular tracking, intent alignment and payload tilt
    of every Table II row at each mass, the paper's beside."""
    from paint_data.eval.paper import PAPER_METHOD_NAMES, PAPER_TABLE2

    methods = data["results"]["methods"]
    masses = list(next(iter(methods.values()))["per_mass"])
    columns = (("lin_tracking_error", "lin. tracking (m/s)", True),
               ("ang_tracking_error", "ang. tracking (rad/s)", True),
               ("intent_alignment", "intent alignment", True),
               ("payload_tilt_deg", "payload tilt (°)", False))
    header = []
    for _, label, paper in columns:
        header += [label, "paper"] if paper else [label]
    lines = [HEADLINE_BEGIN, "", f"{' / '.join(masses)} kg in every cell.", "",
             "| method | " + " | ".join(header) + " |", "|---" * (len(header) + 1) + "|"]
    for method, row in methods.items():
        cells = []
        for metric, _, paper in columns:
            digits = 1 if metric == "payload_tilt_deg" else 3
            cells.append(" / ".join(_f(row["per_mass"][m].get(metric), digits) for m in masses))
            if paper:
                theirs = PAPER_TABLE2.get(method, {}).get(metric)
                cells.append(" / ".join(_f(v) for v in theirs) if theirs else "—")
        name = PAPER_METHOD_NAMES.get(method, method)
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    deployable = [m for m in methods if m not in ("teacher", "admittance")]
    best = []
    for mass in masses:
        tracking = {m: methods[m]["per_mass"][mass].get("lin_tracking_error") for m in deployable}
        winner = min((m for m in tracking if tracking[m] is not None), key=tracking.get)
        note = (f" (PAINT-8 {_f(tracking['paint_8'])})" if winner != "paint_8"
                and tracking.get("paint_8") is not None else "")
        best.append(f"{mass} kg {PAPER_METHOD_NAMES.get(winner, winner)} "
                    f"{_f(tracking[winner])}{note}")
    lines += ["", "Lowest linear tracking error of the deployable methods (not the teacher, "
              "which reads the true wrench): " + "; ".join(best) + ".",
              "", _source(data), "", HEADLINE_END]
    return "\n".join(lines)


def _teams_page(results: dict) -> list[str]:
    lines = ["# Results: teams", ""]
    if "scalability" in results:
        data = results["scalability"]
        rows = data["results"]["rows"]
        lines += ["## Scalability: intent alignment (success rate), long box, flat", "",
                  _source(data), ""]
        masses = sorted({r["mass"] for r in rows if r["sweep"] == "mass"})
        for method in dict.fromkeys(r["method"] for r in rows):
            lines += [f"### {method}", "", "| robots | " + " | ".join(
                f"{m:g} kg" for m in masses) + " | internal force share |",
                "|---" * (len(masses) + 2) + "|"]
            for robots in sorted({r["robots"] for r in rows}):
                cells = [r for r in rows if r["method"] == method and r["sweep"] == "mass"
                         and r["robots"] == robots]
                by_mass = {r["mass"]: r for r in cells}
                share = [r["internal_force_share"] for r in cells
                         if r.get("internal_force_share") is not None]
                lines.append(f"| {robots} | " + " | ".join(
                    f"{_f(by_mass[m]['intent_alignment'])} ({_f(by_mass[m]['success_rate'], 2)})"
                    if m in by_mass else "—" for m in masses) +
                    f" | {_f(sum(share) / len(share)) if share else '—'} |")
            lines.append("")
        geometry = [r for r in rows if r["sweep"] == "geometry"]
        if geometry:
            payloads = list(dict.fromkeys(r["payload"] for r in geometry))
            lines += ["### Every geometry: intent alignment (method, robots)", "",
                      "| method | robots | " + " | ".join(payloads) + " |",
                      "|---" * (len(payloads) + 2) + "|"]
            for method in dict.fromkeys(r["method"] for r in geometry):
                for robots in sorted({r["robots"] for r in geometry}):
                    cell = {r["payload"]: r for r in geometry
                            if r["method"] == method and r["robots"] == robots}
                    lines.append(f"| {method} | {robots} | " + " | ".join(
                        _f(cell[p]["intent_alignment"]) if p in cell else "—"
                        for p in payloads) + " |")
            lines.append("")
    if "large_teams" in results:
        data = results["large_teams"]
        rows = data["results"]["rows"]
        masses = sorted({r["mass"] for r in rows})
        lines += ["## Teams of 6 and 8: intent alignment (success rate), flat", "",
                  _source(data), "",
                  "| method | payload | robots | " + " | ".join(f"{m:g} kg" for m in masses)
                  + " | tilt (°) | spacing CoV | internal force share |",
                  "|---" * (len(masses) + 6) + "|"]
        for key in dict.fromkeys((r["method"], r["payload"], r["robots"]) for r in rows):
            cells = [r for r in rows if (r["method"], r["payload"], r["robots"]) == key]
            by_mass = {r["mass"]: r for r in cells}
            mean = partial(_mean_of, cells)
            lines.append("| {} | {} | {} | ".format(*key) + " | ".join(
                f"{_f(by_mass[m]['intent_alignment'])} ({_f(by_mass[m]['success_rate'], 2)})"
                if m in by_mass else "—" for m in masses)
                + f" | {mean('payload_tilt_deg', 1)} | {mean('spacing_cov', 3)} | "
                f"{mean('internal_force_share', 2)} |")
        lines += ["", "Tilt, spacing CoV and internal force share: the mean over the masses.",
                  ""]
    if "mixed_team" in results:
        data = results["mixed_team"]
        lines += ["## Mixed arm + legs team, long box", "", _source(data), "",
                  "| team | grasp (s) | " + " | ".join(MIXED_METRICS) + " |",
                  "|---" * (len(MIXED_METRICS) + 2) + "|"]
        for r in data["results"]["rows"]:
            lines.append(f"| {r['team']} | {r['grasp_s']:g} | " + " | ".join(
                _f(r.get(m)) for m in MIXED_METRICS) + " |")
        lines.append("")
    return lines


def _partners_page(results: dict) -> list[str]:
    lines = ["# Results: partners", ""]
    if "partners" not in results:
        return lines
    data = results["partners"]
    rows = data["results"]["rows"]
    lines += ["## Every partner x method (mean over masses and terrains)", "", _source(data),
              "", "| method | partner | " + " | ".join(PARTNER_METRICS) + " |",
              "|---" * (len(PARTNER_METRICS) + 2) + "|"]
    for method in dict.fromkeys(r["method"] for r in rows):
        for partner in dict.fromkeys(r["partner"] for r in rows):
            cell = [r for r in rows if r["method"] == method and r["partner"] == partner]
            means = []
            for metric in PARTNER_METRICS:
                values = [r[metric] for r in cell if r.get(metric) is not None]
                means.append(_f(sum(values) / len(values)) if values else "—")
            lines.append(f"| {method} | {partner} | " + " | ".join(means) + " |")
    estimators = data["results"]["estimators"]
    if estimators:
        names = list(next(iter(estimators.values())))
        lines += ["", "## The estimator per partner", "",
                  "`scripted-only (shipped)` is the estimator `pipelines/partners.py "
                  "--estimator` was given, trained on the scripted partner alone (in the "
                  "reproduction, the `table2` stage's PAINT-8 estimator, not the shipped "
                  "file); `mixed` is trained on teacher data of every partner and "
                  "random steps, `mixed + DAgger` after one DAgger round. Offline: MAE on "
                  "held-out teacher data (N, N·m); online: with the teacher acting on the "
                  "estimate at 4 kg.", "",
                  "| estimator | partner | " + " | ".join(names) + " |",
                  "|---" * (len(names) + 2) + "|"]
        for label, values in estimators.items():
            estimator, _, partner = label.partition("|")
            lines.append(f"| {estimator} | {partner} | " + " | ".join(
                _f(values.get(n)) for n in names) + " |")
    return lines + [""]


def _estimators_page(results: dict) -> list[str]:
    lines = ["# Results: the intent estimator", ""]
    for stage, title, keys in (
            ("estimator_ablation", "History ablation: test MAE, force (N) / torque (N·m)",
             ("method",)),
            ("embodiment_estimators", "Legs beside arm: test MAE, force (N) / torque (N·m)",
             ("embodiment", "method"))):
        if stage not in results:
            continue
        data = results[stage]
        rows = [r for r in data["results"]["rows"] if r["slice"] == "all"]
        histories = sorted({r["history"] for r in rows})
        lines += [f"## {title}", "", _source(data), "",
                  "| " + " | ".join(keys) + " | " + " | ".join(f"H = {h}" for h in histories)
                  + " |", "|---" * (len(keys) + len(histories)) + "|"]
        for group in dict.fromkeys(tuple(r[k] for k in keys) for r in rows):
            cells = {r["history"]: r for r in rows if tuple(r[k] for k in keys) == group}
            lines.append("| " + " | ".join(map(str, group)) + " | " + " | ".join(
                f"{_f(cells[h]['force_mae_n'], 2)} / {_f(cells[h]['torque_mae_nm'], 2)}"
                if h in cells else "—" for h in histories) + " |")
        lines.append("")
    if "saliency" in results:
        data = results["saliency"]
        dominant, lags = data["results"]["dominant"], data["results"]["lags"]
        lines += ["## Saliency: which arm joints the estimator reads, and with what lag", "",
                  _source(data), "",
                  "| output | joints by position saliency (share) | position / velocity / "
                  "previous command | response lag (s) | saliency lag (s) |",
                  "|---|---|---|---|---|"]
        for output, row in dominant.items():
            joints = ", ".join(f"{j} {row['share'][j]:.2f}"
                               for j in row["joints_by_position_saliency"][:3])
            totals = row["group_totals"]
            share = sum(totals.values()) or 1.0
            groups = " / ".join(f"{totals[g] / share:.2f}" for g in ("position", "velocity",
                                                                     "action"))
            lag = lags.get(output, {})
            lines.append(f"| {output} | {joints} | {groups} | "
                         f"{_f(lag.get('response_lag_s'), 2)} | "
                         f"{_f(lag.get('saliency_lag_s'), 2)} |")
        lines.append("")
    return lines


def read_results(results_dir: str | Path) -> dict[str, dict]:
    """Stage -> results JSON of ``results_dir``, in the graph's order."""
    from paint_data.reproduce.stages import STAGE_NAMES

    results_dir = Path(results_dir)
    found = {p.stem: json.loads(p.read_text()) for p in results_dir.glob("*.json")}
    results = {name: found[name] for name in STAGE_NAMES if name in found}
    if not results:
        raise ConfigError(f"{results_dir} holds no results (*.json); run paint-data "
                          "reproduce first")
    return results


def render_pages(results_dir: str | Path) -> dict[str, str]:
    """The pages (file name -> Markdown) that ``results_dir``'s JSON files generate (their
    figures: :func:`write_pages`)."""
    from paint_data.reproduce.figures import figure_lines
    from paint_data.reproduce.stages import STAGE_NAMES

    results = read_results(results_dir)
    pages = {}
    table2 = ["# Results: Table II", ""]
    for stage, title, paper in (("table2", "Table II (arm)", True),
                                ("legs_table2", "Table II (legs: no arm, no paper column)",
                                 False)):
        if stage in results:
            table2 += _table2_page(results[stage], title, paper)
    if "teacher_eval" in results:
        data = results["teacher_eval"]
        per_mass = data["results"]["per_mass"]
        table2 += ["## The teacher alone", "", _source(data), "",
                   "| mass (kg) | " + " | ".join(TABLE2_METRICS) + " |",
                   "|---" * (len(TABLE2_METRICS) + 1) + "|"]
        table2 += [f"| {m} | " + " | ".join(_f(v.get(k)) for k in TABLE2_METRICS) + " |"
                   for m, v in per_mass.items()] + [""]
    pages["table2.md"] = table2
    pages["teams.md"] = _teams_page(results)
    pages["partners.md"] = _partners_page(results)
    pages["estimators.md"] = _estimators_page(results)
    for page, image in figure_lines(results).items():
        pages[page][2:2] = [image, ""]
    for lines in pages.values():
        if len(lines) <= 2:
            lines.append("Not measured by `paint-data reproduce` yet: its stages have no "
                         "results in this folder.")
    index = ["# Results", "",
             "Generated by `paint-data results-pages` from `results/*.json`, which "
             "`paint-data reproduce --profile full` writes (copy its `results/` here). Do not "
             "edit these pages by hand: a test regenerates them.", "",
             "| stage | profile | minutes (2 cores) | key | results |", "|---|---|---|---|---|"]
    for stage, data in results.items():
        minutes = f"{data['seconds'] / 60:.1f}" if data.get("seconds") else "—"
        index.append(f"| {stage} | {data['profile']} | {minutes} | `{data['key']}` | "
                     f"`results/{stage}.json` |")
    missing = [name for name in STAGE_NAMES if name not in results]
    if missing:
        index += ["", "Not run yet: " + ", ".join(f"`{name}`" for name in missing) + "."]
    index += ["", "Pages: [Table II](table2.md), [teams](teams.md), [partners](partners.md), "
              "[estimators](estimators.md).", ""]
    pages["index.md"] = index
    return {name: "\n".join(lines).rstrip() + "\n" for name, lines in pages.items()}


def write_pages(results_dir: str | Path, out: str | Path,
                readme: str | Path | None = None) -> list[Path]:
    """Write :func:`render_pages` into ``out`` and, when ``results_dir`` has Table II and
    ``readme`` is given, its headline table between the README's markers."""
    from paint_data.reproduce.figures import draw_figures

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in render_pages(results_dir).items():
        (out / name).write_text(text)
        written.append(out / name)
    written += draw_figures(read_results(results_dir), out)
    table2 = Path(results_dir) / "table2.json"
    if readme is not None and table2.exists():
        readme = Path(readme)
        text = readme.read_text()
        if HEADLINE_BEGIN not in text or HEADLINE_END not in text:
            raise ConfigError(f"{readme} lacks the generated-table markers {HEADLINE_BEGIN!r}"
                              f" ... {HEADLINE_END!r}")
        head, rest = text.split(HEADLINE_BEGIN, 1)
        _, tail = rest.split(HEADLINE_END, 1)
        readme.write_text(head + headline_table(json.loads(table2.read_text())) + tail)
        written.append(readme)
    return written
