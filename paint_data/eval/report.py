"""Batch evaluation report: one self-contained HTML file from run directories.

Every figure and clip is embedded as a data URI and there is no script beyond a load check, so
the file opens from disk without a server. Recognised run directories (by the files they hold):

    eval        metrics.json with "per_mass" (from ``paint-data eval --out``), episode_*kg.png
                and clip.mp4 (a short H.264 video of episode 0, embedded as ``<video>``)
    estimator   metrics.json with "test" (``train-estimator``), summary.md, loss.png
    student     metrics.json with "phases" (``train-student``), curve.png
    teacher     train_summary.json (``train-teacher``), learning_curve.png
    saliency    saliency.json, saliency.png, components.png, saliency.md
    table       table2.json (``pipelines/table2.py``) or ablation.json (estimator ablation)
    partners    matrix.md (``pipelines/partners.py``), effort.png, trace_*.png, estimators.md
    teams       scalability.md (``pipelines/scalability.py``), mass.png, geometry.png;
                mixed_team.md (``pipelines/mixed_team.py``); large_teams.md
                (``pipelines/large_teams.py``)
    embodiments embodiments.md (``pipelines/embodiment_estimators.py``), embodiments*.png

Evaluations are gathered into one Table II style table (methods side by side, masses as
a / b / c) and per-mass bar charts; every section names its source directory, the command that
produced it and, where recorded, the dataset and model files.
"""

from __future__ import annotations

import base64
import html
import io
import json
from pathlib import Path

from paint_data.errors import ConfigError
from paint_data.eval.evaluate import UNITS
from paint_data.eval.metrics import ESTIMATION_METRIC_NAMES, METRIC_NAMES
from paint_data.provenance import git_commit
from paint_data.validation import check_output_file

__all__ = ["build_report", "markdown_tables_to_html"]

STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1150px; color: #222; }
h1 { font-size: 1.6em; } h2 { margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.88em; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #f3f3f3; }
img { max-width: 100%; margin: 0.5em 0; border: 1px solid #eee; }
video { display: block; margin: 0.5em 0; border: 1px solid #eee; }
.meta { color: #666; font-size: 0.85em; } code { font-size: 0.9em; }
"""
LOAD_CHECK = """<script>
window.addEventListener('load', function () {
  var imgs = Array.from(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  document.body.setAttribute('data-images-loaded', ok + '/' + imgs.length);
});
</script>"""


def _img(path_or_bytes, alt: str) -> str:
    data = path_or_bytes if isinstance(path_or_bytes, bytes) else Path(path_or_bytes).read_bytes()
    encoded = base64.b64encode(data).decode()
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{encoded}">'


def _video(path: Path, clip: dict) -> str:
    """An inline, looping, muted MP4 clip; ``data-frames`` / ``data-fps`` say what it holds."""
    encoded = base64.b64encode(path.read_bytes()).decode()
    return (f'<video class="clip" controls muted loop autoplay playsinline '
            f'data-frames="{clip["frames"]}" data-fps="{clip["fps"]}" '
            f'src="data:video/mp4;base64,{encoded}"></video>')


def _table(header: list[str], rows: list[list]) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>"
                   for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def markdown_tables_to_html(text: str) -> str:
    """Pipe tables to HTML tables, ``## `` headings to <h3>, other non-empty lines to
    paragraphs (enough for the Markdown summaries paint-data writes)."""
    out, table = [], []

    def flush():
        if table:
            cells = [[c.strip() for c in line.strip().strip("|").split("|")] for line in table]
            rows = [r for r in cells[1:] if not all(set(c) <= {"-", ":"} for c in r)]
            out.append(_table(cells[0], rows))
            table.clear()

    for line in text.splitlines():
        if line.strip().startswith("|"):
            table.append(line)
            continue
        flush()
        if line.startswith("## "):
            out.append(f"<h3>{html.escape(line[3:].strip())}</h3>")
        elif line.strip() and not line.startswith("#"):
            out.append(f"<p>{html.escape(line.strip())}</p>")
    flush()
    return "\n".join(out)


def _bars(evals: list[tuple[Path, dict]]) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = [n for n in METRIC_NAMES + ESTIMATION_METRIC_NAMES
             if all(n in next(iter(r["per_mass"].values())) for _, r in evals)]
    masses = list(evals[0][1]["per_mass"])
    columns = 3
    rows = (len(names) + columns - 1) // columns
    fig, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 2.8 * rows), squeeze=False)
    width = 0.8 / len(evals)
    for ax, name in zip(axes.flat, names):
        for k, (_, result) in enumerate(evals):
            values = [result["per_mass"].get(m, {}).get(name, np.nan) for m in masses]
            ax.bar(np.arange(len(masses)) + k * width, values, width,
                   label=result["policy"][-40:])
        ax.set_xticks(np.arange(len(masses)) + 0.4 - width / 2, [f"{m} kg" for m in masses])
        unit = f" ({UNITS.get(name, '')})" if UNITS.get(name) else ""
        ax.set_title(name + unit, fontsize=9)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=6)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    plt.close(fig)
    return buffer.getvalue()


def _eval_table(evals: list[tuple[Path, dict]]) -> str:
    masses = list(evals[0][1]["per_mass"])
    names = [n for n in METRIC_NAMES + ESTIMATION_METRIC_NAMES
             if any(n in next(iter(r["per_mass"].values())) for _, r in evals)]
    header = [f"metric ({' / '.join(m + ' kg' for m in masses)})"] + [
        r["policy"] for _, r in evals]
    rows = []
    for name in names:
        unit = f" ({UNITS[name]})" if UNITS.get(name) else ""
        rows.append([name + unit] + [" / ".join(
            f"{r['per_mass'][m][name]:.3f}" if name in r["per_mass"].get(m, {}) else "—"
            for m in masses) for _, r in evals])
    return _table(header, rows)


def _provenance(result: dict) -> str:
    items = []
    for key in ("produced_by", "policy", "estimator", "estimator_mode", "seed", "episodes",
                "terrain", "profile"):
        if result.get(key) not in (None, ""):
            items.append(f"{key}: <code>{html.escape(str(result[key]))}</code>")
    dataset = result.get("dataset")
    if isinstance(dataset, dict):
        items.append(f"dataset: <code>{html.escape(str(dataset.get('path')))}</code> "
                     f"({dataset.get('episodes')} episodes, {dataset.get('frames')} frames)")
    return f'<p class="meta">{"; ".join(items)}</p>' if items else ""


def _section(title: str, source: Path, body: str) -> str:
    return (f"<h2>{html.escape(title)}</h2><p class='meta'>source: <code>"
            f"{html.escape(str(source))}</code></p>{body}")


def _run_sections(run: Path) -> tuple[list[str], tuple[Path, dict] | None]:
    sections, evaluation = [], None
    metrics = run / "metrics.json"
    data = json.loads(metrics.read_text()) if metrics.exists() else None
    if data is not None and "per_mass" in data:
        evaluation = (run, data)
        traces = "".join(_img(p, p.name) for p in sorted(run.glob("episode_*kg.png")))
        if data.get("clip") and (run / data["clip"]["path"]).exists():
            traces = _video(run / data["clip"]["path"], data["clip"]) + traces
        sections.append(_section(f"Evaluation: {data['policy']}", run,
                                 _provenance(data) + traces))
    elif data is not None and "test" in data:
        body = _provenance(data)
        if (run / "summary.md").exists():
            body += markdown_tables_to_html((run / "summary.md").read_text())
        if (run / "loss.png").exists():
            body += _img(run / "loss.png", "training curve")
        sections.append(_section(f"Estimator: {data['kind']}, H = {data['history']}", run, body))
    elif data is not None and "phases" in data:
        rows = []
        for phase in data["phases"]:
            loop = phase.get("closed_loop") or {}
            rows.append([phase["phase"], phase["frames"], f"{phase['seconds']:.0f}"] + [
                f"{v['lin_tracking_error']:.3f} / {v['ang_tracking_error']:.3f} / "
                f"{v['intent_alignment']:.3f}" for v in loop.values()])
        masses = list((data["phases"][0].get("closed_loop") or {}).keys())
        body = _provenance(data) + _table(
            ["phase", "frames", "seconds"] + [f"{m} kg: lin / ang / align" for m in masses],
            rows)
        if (run / "curve.png").exists():
            body += _img(run / "curve.png", "distillation curve")
        sections.append(_section("Student distillation", run, body))
    if (run / "train_summary.json").exists():
        summary = json.loads((run / "train_summary.json").read_text())
        body = _table(["iterations", "env steps", "env steps/s", "minutes"], [[
            summary["iterations"], f"{summary['env_steps']:,}",
            f"{summary['env_steps_per_s']:,.0f}", f"{summary['total_seconds'] / 60:.1f}"]])
        if (run / "learning_curve.png").exists():
            body += _img(run / "learning_curve.png", "learning curve")
        sections.append(_section(f"PPO training: {Path(summary['teacher']).name}", run, body))
    if (run / "saliency.json").exists():
        body = ""
        if (run / "saliency.md").exists():
            body += markdown_tables_to_html((run / "saliency.md").read_text())
        for name in ("saliency.png", "components.png"):
            if (run / name).exists():
                body += _img(run / name, name)
        sections.append(_section("Estimator saliency", run, body))
    for name, title in (("table2", "Table II reproduction"),
                        ("ablation", "Estimator history ablation"),
                        ("embodiments", "Estimator: legs beside arm"),
                        ("mixed_team", "Mixed arm + legs team"),
                        ("large_teams", "Teams of 6 and 8")):
        if (run / f"{name}.md").exists():
            body = markdown_tables_to_html((run / f"{name}.md").read_text())
            for png in sorted(run.glob(f"{name}*.png")):
                body += _img(png, png.name)
            sections.append(_section(title, run, body))
    for name, title, figures in (
            ("matrix", "Partner matrix", ["effort.png", *sorted(
                p.name for p in run.glob("trace_*.png"))]),
            ("scalability", "Teams: scalability", ["mass.png", "geometry.png"])):
        if (run / f"{name}.md").exists():
            body = markdown_tables_to_html((run / f"{name}.md").read_text())
            if name == "matrix" and (run / "estimators.md").exists():
                body += markdown_tables_to_html((run / "estimators.md").read_text())
            for png in figures:
                if (run / png).exists():
                    body += _img(run / png, png)
            sections.append(_section(title, run, body))
    return sections, evaluation


def build_report(runs: list[str | Path], out: str | Path, title: str = "paint-data report",
                 preface: str = "") -> Path:
    """Write the HTML report of ``runs`` to ``out``; ConfigError names a run it cannot read.
    ``preface`` (HTML) goes after the title."""
    check_output_file(out)
    sections, evals = [], []
    for run in map(Path, runs):
        if not run.is_dir():
            raise ConfigError(f"run directory {run} does not exist")
        found, evaluation = _run_sections(run)
        if not found:
            raise ConfigError(f"{run} holds no run paint-data can report (no metrics.json, "
                              "train_summary.json, saliency.json, table2.md, ablation.md, "
                              "embodiments.md, mixed_team.md, large_teams.md, matrix.md or "
                              "scalability.md)")
        sections += found
        if evaluation is not None:
            evals.append(evaluation)
    summary = ""
    if evals:
        comparable = [e for e in evals if list(e[1]["per_mass"]) == list(evals[0][1]["per_mass"])]
        summary = _section("Closed-loop metrics (Table II layout)", Path(", ".join(
            str(r) for r, _ in comparable)), _eval_table(comparable) + _img(
            _bars(comparable), "per-mass metrics"))
    commit = git_commit(short=True)
    head = (f"<h1>{html.escape(title)}</h1><p class='meta'>{len(runs)} run directories"
            f"{'; paint-data commit ' + commit if commit else ''}</p>")
    document = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
                f"</title><style>{STYLE}</style></head><body>{head}{preface}{summary}"
                f"{''.join(sections)}{LOAD_CHECK}</body></html>")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(document)
    return out
