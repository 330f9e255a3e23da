"""The committed results (``results/*.json``, written by ``paint-data reproduce``) and the pages
generated from them agree: the docs' results pages and the README's headline table."""

import json
from pathlib import Path

from paint_data.reproduce.figures import figure_lines
from paint_data.reproduce.graph import stage_keys
from paint_data.reproduce.results import (
    HEADLINE_BEGIN,
    HEADLINE_END,
    headline_table,
    read_results,
    render_pages,
)
from paint_data.reproduce.stages import STAGE_NAMES, paper_stages

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"


def test_the_committed_results_are_full_profile_stage_results():
    files = sorted(RESULTS.glob("*.json"))
    assert any(p.stem == "table2" for p in files), "results/table2.json must be committed"
    for path in files:
        data = json.loads(path.read_text())
        assert data["stage"] == path.stem and path.stem in STAGE_NAMES
        assert data["profile"] == "full", f"{path.name}: only full-profile results are published"
        assert data["key"] and data["results"]


def test_each_committed_result_comes_from_the_graph_as_it_stands():
    # A stage's key hashes its command, its pipeline script and the keys it reads: a result
    # under another key was measured by a command or script that is no longer the graph's.
    keys = stage_keys(paper_stages("full"), ROOT)
    stale = {p.stem: json.loads(p.read_text())["key"] for p in sorted(RESULTS.glob("*.json"))}
    stale = {stage: key for stage, key in stale.items() if key != keys[stage]}
    assert not stale, (f"results/ under keys the full graph no longer has: {stale}; rerun "
                       f"those stages (paint-data reproduce --profile full --only ...)")


def test_the_results_pages_are_what_the_committed_results_generate():
    pages = render_pages(RESULTS)
    for name, text in pages.items():
        path = ROOT / "docs" / "results" / name
        assert path.exists(), f"run: paint-data results-pages (missing {path})"
        assert path.read_text() == text, f"{path} is stale: run paint-data results-pages"
    committed = {p.name for p in (ROOT / "docs" / "results").glob("*.md")}
    assert committed == set(pages), committed ^ set(pages)
    for name, image in figure_lines(read_results(RESULTS)).items():
        figure = ROOT / "docs" / "results" / image.rsplit("(", 1)[1].rstrip(")")
        assert image in pages[name] and figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_readme_headline_table_is_generated_from_the_results():
    readme = (ROOT / "README.md").read_text()
    start = readme.index(HEADLINE_BEGIN)
    end = readme.index(HEADLINE_END) + len(HEADLINE_END)
    table2 = json.loads((RESULTS / "table2.json").read_text())
    assert readme[start:end] == headline_table(table2), "run: paint-data results-pages --readme"
