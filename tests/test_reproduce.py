"""``paint-data reproduce``: the stage graph (cache keys, resume after SIGKILL, failures), the
smoke profile end to end, and its results as data."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_run import one_error_line, run, run_in_process

from paint_data.datasets.inspect import inspect_dataset
from paint_data.errors import ConfigError
from paint_data.reproduce.graph import (
    Stage,
    dependencies,
    order,
    run_graph,
    stage_keys,
    stage_processes,
)
from paint_data.reproduce.results import render_pages
from paint_data.reproduce.stages import PROFILES, STAGE_NAMES, paper_stages

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable


def _append(text: str) -> tuple[str, ...]:
    """A command appending ``text`` to ``{out}/trace``."""
    return ("bash", "-c", f"echo {text} >> {{out}}/trace")


def _graph(tmp_path: Path, b_text: str = "b") -> list[Stage]:
    if not (tmp_path / "input.txt").exists():
        (tmp_path / "input.txt").write_text("one")
    return [
        Stage("a", _append("a"), inputs=("input.txt",)),
        Stage("b", ("bash", "-c", f"cat {{a}}/trace > {{out}}/trace; echo {b_text} >> "
                                  "{out}/trace")),
        Stage("c", ("bash", "-c", "cat {a}/trace > {out}/trace; echo c >> {out}/trace")),
    ]


def test_dependencies_are_the_stages_a_command_names_and_order_follows_them(tmp_path):
    stages = _graph(tmp_path)
    assert dependencies(stages[1]) == ["a"] and dependencies(stages[0]) == []
    assert [s.name for s in order(stages[::-1])] == ["a", "c", "b"]
    with pytest.raises(ConfigError, match="reads stage 'x', which does not exist"):
        order([Stage("y", ("echo", "{x}"))])
    with pytest.raises(ConfigError, match="cycle: p -> q -> p"):
        order([Stage("p", ("echo", "{q}")), Stage("q", ("echo", "{p}"))])


def test_a_changed_input_reruns_its_stage_and_what_reads_it_and_nothing_else(tmp_path):
    out = tmp_path / "run"
    first = run_graph(_graph(tmp_path), out, tmp_path)
    assert [r.status for r in first] == ["ran"] * 3
    assert (out / "b" / "trace").read_text() == "a\nb\n"
    again = run_graph(_graph(tmp_path), out, tmp_path)
    assert [r.status for r in again] == ["cached"] * 3
    assert [r.key for r in again] == [r.key for r in first]
    changed = run_graph(_graph(tmp_path, b_text="B"), out, tmp_path)  # b's command
    assert [r.status for r in changed] == ["cached", "ran", "cached"]
    assert (out / "b" / "trace").read_text() == "a\nB\n"  # rerun in a fresh directory
    (tmp_path / "input.txt").write_text("two")  # a's input file: every stage reruns
    assert [r.status for r in run_graph(_graph(tmp_path, "B"), out, tmp_path)] == ["ran"] * 3
    only = run_graph(_graph(tmp_path, "B"), tmp_path / "only", tmp_path, only=["c"])
    assert [r.name for r in only] == ["a", "c"]
    foreign = tmp_path / "foreign"
    (foreign / "a").mkdir(parents=True)
    (foreign / "a" / "keep.txt").write_text("not ours")
    with pytest.raises(ConfigError, match="was not written by reproduce"):
        run_graph(_graph(tmp_path, "B"), foreign, tmp_path)
    assert (foreign / "a" / "keep.txt").read_text() == "not ours"


def test_a_resumed_stage_counts_the_time_its_killed_attempt_ran(tmp_path):
    """Until the last file it wrote anywhere in its folder, not only its own log."""
    stage = Stage("a", _append("a"))
    folder = tmp_path / "run" / "a"
    folder.mkdir(parents=True)
    now = time.time()
    key = stage_keys([stage], tmp_path)["a"]
    (folder / ".pending.json").write_text(json.dumps({"key": key, "started": now - 100}))
    (folder / "log.txt").write_text("$ the killed attempt\n")
    os.utime(folder / "log.txt", (now - 95, now - 95))  # written once, as it started
    (folder / "method").mkdir()
    (folder / "method" / "model_100.pt").write_text("a checkpoint")
    os.utime(folder / "method" / "model_100.pt", (now - 40, now - 40))  # 60 s after it began
    [run] = run_graph([stage], tmp_path / "run", tmp_path)
    assert run.status == "resumed" and 60 <= run.seconds < 70, run
    assert json.loads((folder / "stage.json").read_text())["seconds"] == round(run.seconds, 1)


def test_a_failed_stage_names_its_log_and_keeps_the_finished_ones(tmp_path):
    stages = [Stage("a", _append("a")), Stage("b", ("bash", "-c", "echo broken >&2; exit 3")),
              Stage("c", ("bash", "-c", "cat {b}/trace"))]
    with pytest.raises(ConfigError, match=r"stage 'b' failed \(broken\); its output: .*b/log"):
        run_graph(stages, tmp_path / "run", tmp_path, jobs=2)
    assert json.loads((tmp_path / "run" / "a" / "stage.json").read_text())["status"] == "ran"
    assert not (tmp_path / "run" / "c").exists()  # never started: it reads the failed stage
    assert [r.status for r in run_graph(stages[:1], tmp_path / "run", tmp_path)] == ["cached"]


def test_a_sigkilled_run_resumes_its_stage_and_its_children_die_with_it(tmp_path):
    """The runner is killed (SIGKILL: no cleanup) while a collect stage writes its dataset;
    the collector dies with it, the stage's committed episodes stay valid, and the rerun
    continues the same dataset (--resume) to a complete one."""
    driver = (
        "import sys; from paint_data.reproduce.graph import run_graph; "
        "from paint_data.reproduce.stages import collect_stage; "
        "stage = collect_stage('data', 'admittance', 24, 2.0, 5, 'test', '--batch-size', '2'); "
        "runs = run_graph([stage], sys.argv[1], '.'); print(runs[0].status)")
    out = tmp_path / "run"
    process = subprocess.Popen([PY, "-c", driver, str(out)], cwd=ROOT, stdout=subprocess.PIPE,
                               text=True)
    info = out / "data" / "data" / "meta" / "info.json"
    deadline = time.time() + 120
    while time.time() < deadline and not (
            info.exists() and json.loads(info.read_text())["total_episodes"] >= 2):
        time.sleep(0.05)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    committed = json.loads(info.read_text())["total_episodes"]
    assert 2 <= committed < 24, "the run must be killed mid-way"
    time.sleep(1.0)  # the collector got SIGKILL from the kernel when its parent died
    assert json.loads(info.read_text())["total_episodes"] == committed
    orphans = stage_processes((out / "data").resolve())  # its workers may still run
    assert not (out / "data" / "stage.json").exists()
    assert inspect_dataset(out / "data" / "data")["problems"] == []
    resumed = subprocess.run([PY, "-c", driver, str(out)], cwd=ROOT, capture_output=True,
                             text=True, timeout=300)
    assert not set(orphans) & set(stage_processes((out / "data").resolve()))  # killed
    assert resumed.returncode == 0, resumed.stderr
    assert resumed.stdout.split() == ["resumed"]
    report = inspect_dataset(out / "data" / "data")
    assert report["problems"] == [] and report["episodes"] == 24
    commands = [line for line in (out / "data" / "log.txt").read_text().splitlines()
                if line.startswith("$ ")]
    assert len(commands) == 2 and commands[1].endswith(" --resume"), commands
    assert stage_processes((out / "data").resolve()) == []  # no worker of either run is left


def test_both_profiles_build_the_same_graph_with_different_budgets():
    smoke, full = paper_stages("smoke"), paper_stages("full")
    assert [s.name for s in smoke] == [s.name for s in full] == list(STAGE_NAMES)
    assert [dependencies(s) for s in smoke] == [dependencies(s) for s in full]
    assert stage_keys(smoke, ROOT) != stage_keys(full, ROOT)
    table2 = " ".join(next(s for s in full if s.name == "table2").argv)
    assert f"--rl-iterations {PROFILES['full'].rl_iterations} " in table2
    with pytest.raises(ConfigError, match="no smoke budget"):
        paper_stages("smoke", teacher="chain")


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """``paint-data reproduce --profile smoke --jobs 2`` run twice into the same directory."""
    out = tmp_path_factory.mktemp("reproduce") / "smoke"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    timings = []
    for _ in range(2):
        started = time.perf_counter()
        done = _run_whole_tree([PY, "-m", "paint_data.cli", "reproduce", "--out", str(out),
                                "--profile", "smoke", "--jobs", "2"], timeout_s=1200, env=env)
        assert done.returncode == 0, done.stderr[-3000:]
        timings.append(time.perf_counter() - started)
    return out, timings


def _run_whole_tree(argv: list[str], timeout_s: float, env: dict) -> subprocess.CompletedProcess:
    """``argv`` run to the end in its own process group; past ``timeout_s`` the whole group
    (its stages' commands and their workers too) is killed and the test fails with the last
    of its output: a hang costs the suite ``timeout_s``, not CI's budget."""
    process = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        stdout, stderr = process.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        stdout, stderr = process.communicate()
        pytest.fail(f"{' '.join(argv[2:])} ran past {timeout_s} s; killed: {stderr[-2000:]}")
    return subprocess.CompletedProcess(argv, process.returncode, stdout, stderr)


def test_the_smoke_profile_runs_every_stage_then_reuses_them_all(smoke):
    out, (first, second) = smoke
    summary = json.loads((out / "reproduce.json").read_text())
    assert [s["name"] for s in summary["stages"]] == list(STAGE_NAMES)
    assert {s["status"] for s in summary["stages"]} == {"cached"}  # the second run
    assert second < first / 3, (first, second)
    for name in STAGE_NAMES:
        stage = json.loads((out / name / "stage.json").read_text())
        assert stage["key"] == next(s["key"] for s in summary["stages"] if s["name"] == name)
    report = (out / "report.html").read_text()
    assert "PAINT reproduction (smoke)" in report and "Table II reproduction" in report
    assert "Smoke profile: tiny budgets" in report
    assert list((out / "videos" / "render").glob("*.mp4"))


def test_the_smoke_results_are_data_the_pages_are_generated_from(smoke, tmp_path):
    out, _ = smoke
    results = {p.stem: json.loads(p.read_text()) for p in (out / "results").glob("*.json")}
    assert set(results) == set(STAGE_NAMES)
    table2 = json.loads((out / "table2" / "table2.json").read_text())["results"]
    ours = results["table2"]["results"]["methods"]
    assert set(ours) == set(table2)
    assert ours["paint_8"]["per_mass"]["4"]["lin_tracking_error"] == pytest.approx(
        table2["paint_8"]["per_mass"]["4"]["lin_tracking_error"], rel=1e-5)
    assert results["dataset"]["results"]["episodes"] == PROFILES["smoke"].dataset_episodes
    for name in STAGE_NAMES:  # each stage's wall time and commit, as its stage.json records
        stage = json.loads((out / name / "stage.json").read_text())
        assert (results[name]["seconds"], results[name]["commit"]) == (stage["seconds"],
                                                                       stage["commit"])
    pages = render_pages(out / "results")
    assert f"{ours['paint_8']['per_mass']['4']['lin_tracking_error']:.3f}" in pages["table2.md"]
    assert set(pages) == {"index.md", "table2.md", "teams.md", "partners.md", "estimators.md"}
    assert "## Teams of 6 and 8" in pages["teams.md"]
    assert run_in_process("results-pages", "--results", str(out / "results"), "--out",
                          str(tmp_path / "pages")).returncode == 0
    assert (tmp_path / "pages" / "teams.md").read_text() == pages["teams.md"]
    for figure in ("table2.png", "teams_mass.png"):  # drawn from the results alone
        assert f"]({figure})" in "".join(pages.values())
        assert (tmp_path / "pages" / figure).read_bytes()[:4] == b"\x89PNG"


def test_bad_reproduce_input_is_one_line_and_exit_2(tmp_path):
    one_error_line(run("reproduce", "--out", str(tmp_path / "r"), "--only", "table3"),
                   "--only: unknown stage 'table3'")
    one_error_line(run("reproduce", "--out", str(tmp_path / "r"), "--teacher", "chain"),
                   "no smoke budget")
    one_error_line(run("results-pages", "--results", str(tmp_path), "--out",
                       str(tmp_path / "p")), "holds no results")


def test_list_prints_every_stage_with_its_key_and_command_and_writes_nothing(tmp_path):
    listed = run_in_process("reproduce", "--out", str(tmp_path / "r"), "--profile", "full",
                            "--list")
    assert listed.returncode == 0, listed.stderr
    keys = stage_keys(paper_stages("full"), ROOT)
    for name in STAGE_NAMES:
        assert f"{name}  (reads: " in listed.stdout and f"key {keys[name]})" in listed.stdout
    assert "pipelines/table2.py --dataset {dataset}/data" in listed.stdout
    assert not (tmp_path / "r").exists()


# a runner of one stage whose command (bash) leaves two workers (sleeps) of its own
SLEEPING_STAGE = (
    "import sys; from paint_data.reproduce.graph import Stage, run_graph; "
    "stage = Stage('g', ('bash', '-c', 'sleep 300 & sleep 300 & wait')); "
    "run_graph([stage], sys.argv[1], '.')")


def _start_sleeping_stage(out: Path) -> subprocess.Popen:
    """The runner of :data:`SLEEPING_STAGE` into ``out``, once its three processes live."""
    process = subprocess.Popen([PY, "-c", SLEEPING_STAGE, str(out)], cwd=ROOT)
    deadline = time.time() + 30
    while time.time() < deadline and len(stage_processes((out / "g").resolve())) < 3:
        time.sleep(0.05)
    return process


def test_a_rerun_kills_what_a_killed_runs_command_left_running(tmp_path):
    """A command's own children outlive a SIGKILLed runner (only the command itself dies with
    it); the next run finds them by the stage directory in their environment and kills them
    before it touches that directory."""
    out = tmp_path / "run"
    process = _start_sleeping_stage(out)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    time.sleep(0.5)
    left = stage_processes((out / "g").resolve())
    assert len(left) == 2, left  # the two sleeps; bash died with the runner
    rerun = subprocess.Popen([PY, "-c", SLEEPING_STAGE, str(out)], cwd=ROOT)
    try:
        deadline = time.time() + 30
        while time.time() < deadline and set(left) & set(stage_processes((out / "g").resolve())):
            time.sleep(0.05)
        assert not set(left) & set(stage_processes((out / "g").resolve()))  # (zombies: gone)
    finally:
        rerun.kill()
        rerun.wait()
        time.sleep(0.5)
        from paint_data.reproduce.graph import kill_stage_processes

        kill_stage_processes((out / "g").resolve())


def test_sigterm_stops_the_commands_and_their_workers_too(tmp_path):
    """``kill`` (SIGTERM) on the runner leaves no process of the stage behind (the workers of a
    command outlive a runner that dies without cleaning up)."""
    out = tmp_path / "run"
    process = _start_sleeping_stage(out)
    assert len(stage_processes((out / "g").resolve())) == 3
    process.terminate()
    assert process.wait(timeout=30) == 128 + signal.SIGTERM
    assert stage_processes((out / "g").resolve()) == []
    assert (out / "g" / ".pending.json").exists()  # resumable, not marked done
