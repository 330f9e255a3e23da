"""The batch report: built from real run directories, rendered in headless Chromium."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import av
import chromium
import pytest

from paint_data.errors import PaintDataError
from paint_data.eval.evaluate import evaluate
from paint_data.eval.report import build_report, markdown_tables_to_html
from paint_data.sim.env import EnvConfig

ARTIFACTS = Path(os.environ.get("PAINT_DATA_TEST_ARTIFACTS",
                                Path(__file__).resolve().parents[1] / "test-artifacts"))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    base = EnvConfig(episode_seconds=1.5)
    for policy in ("admittance", "damped-arm"):
        evaluate(policy, base, masses=(2.0, 8.0), episodes=2, seed=0, out=root / policy)
    (root / "table").mkdir()
    (root / "table" / "ablation.md").write_text("| method | H | force |\n|---|---|---|\n"
                                                 "| mlp | 8 | 1.25 |\n")
    return [root / "admittance", root / "damped-arm", root / "table"]


CLIP_CHECK = """(async () => {
  if (document.readyState !== 'complete')
    await new Promise(r => window.addEventListener('load', r, {once: true}));
  const out = [];
  for (const v of document.querySelectorAll('video.clip')) {
    if (v.readyState < 1) await new Promise(r => v.addEventListener('loadedmetadata', r,
                                                                    {once: true}));
    v.pause();
    const fps = Number(v.dataset.fps), frames = Number(v.dataset.frames);
    let seeked = 0;
    for (let k = 0; k < frames; k++) {
      await new Promise(r => { v.addEventListener('seeked', r, {once: true});
                               v.currentTime = (k + 0.5) / fps; });
      seeked++;
    }
    v.currentTime = 0;
    await v.play();
    const start = v.currentTime;
    await new Promise(r => setTimeout(r, 400));
    out.push({duration: v.duration, width: v.videoWidth, frames, fps, seeked,
              advanced: v.currentTime - start, error: v.error && v.error.code});
  }
  return out;
})()"""


def test_eval_writes_a_clip_of_episode_0(runs):
    clip = json.loads((runs[0] / "metrics.json").read_text())["clip"]
    assert clip["fps"] == 10 and clip["frames"] == 15 and clip["duration_s"] == 1.5
    with av.open(str(runs[0] / clip["path"])) as container:
        assert sum(1 for _ in container.decode(video=0)) == 15


def test_report_holds_tables_traces_and_provenance(runs, tmp_path):
    path = build_report(runs, tmp_path / "report.html", title="test report")
    text = path.read_text()
    assert text.count('<video class="clip"') == 2  # one clip per evaluated method
    assert text.count("<img") >= 5  # 2 traces per eval run + the per-mass bars
    assert "Closed-loop metrics" in text and "damped-arm" in text and "admittance" in text
    assert "lin_tracking_error (m/s)" in text and "<td>mlp</td>" in text
    assert "src=\"http" not in text and "src='http" not in text  # nothing fetched


def test_report_refuses_unknown_directories(tmp_path):
    with pytest.raises(PaintDataError, match="does not exist"):
        build_report([tmp_path / "nope"], tmp_path / "r.html")
    (tmp_path / "empty").mkdir()
    with pytest.raises(PaintDataError, match="holds no run"):
        build_report([tmp_path / "empty"], tmp_path / "r.html")


def test_markdown_tables_become_html_tables():
    out = markdown_tables_to_html("Intro line\n\n| a | b |\n|---|---|\n| 1 | 2 |\n")
    assert "<p>Intro line</p>" in out and "<th>a</th>" in out and "<td>2</td>" in out
    assert "---" not in out


@pytest.mark.skipif(shutil.which("chromium") is None, reason="Debian's chromium is not "
                    "installed (apt-get install chromium; .ci/run does it as root)")
def test_report_renders_in_headless_chromium_with_every_figure_loaded(runs, tmp_path):
    path = build_report(runs, tmp_path / "report.html")
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
             f"--user-data-dir={tmp_path / 'profile'}"]
    dom = subprocess.run(["chromium", *flags, "--dump-dom", path.as_uri()],
                         capture_output=True, text=True, timeout=120).stdout
    images = dom.count("<img")
    assert images >= 5 and f'data-images-loaded="{images}/{images}"' in dom
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    shot = ARTIFACTS / "report.png"
    subprocess.run(["chromium", *flags, "--window-size=1200,2000",
                    f"--screenshot={shot}", path.as_uri()], capture_output=True, timeout=120)
    assert shot.stat().st_size > 20_000  # the rendered page, kept with the test artefacts


@pytest.mark.skipif(not chromium.AVAILABLE, reason="Debian's chromium is not installed")
def test_report_clips_load_and_play_in_headless_chromium(runs, tmp_path):
    path = build_report(runs, tmp_path / "report.html")
    clips = chromium.evaluate(path.as_uri(), CLIP_CHECK, tmp_path / "cdp")
    assert len(clips) == 2
    for clip in clips:
        assert clip["error"] is None and clip["width"] == 320
        assert clip["duration"] == pytest.approx(clip["frames"] / clip["fps"], abs=0.05)
        assert clip["seeked"] == clip["frames"] == 15  # every frame can be shown
        assert clip["advanced"] > 0  # it plays
