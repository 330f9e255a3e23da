"""pipelines/family_check.py: issue 30's bars measured on real (tiny) runs of the shipped files;
each bar's verdict follows from the numbers it prints."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "pipelines" / "family_check.py"
sys.path.insert(0, str(ROOT / "pipelines"))

import family_check  # noqa: E402


def _run(*argv, timeout=600):
    return subprocess.run([sys.executable, str(SCRIPT), *argv], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture(scope="module")
def checked(tmp_path_factory):
    out = tmp_path_factory.mktemp("family_check")
    result = _run("--steps", "table2,teams,pair", "--episodes", "1", "--table2-episodes", "1",
                  "--seconds", "1", "--masses", "12,28", "--workers", "2", "--out", str(out))
    assert result.returncode == 0, result.stderr[-2000:]
    return out


def test_the_table2_bars_follow_from_the_evaluations(checked):
    bars = {b["bar"]: b for b in json.loads((checked / "verdict.json").read_text())}
    teacher = json.loads((checked / "table2" / "teacher" / "metrics.json").read_text())
    lin = [teacher["per_mass"][m]["lin_tracking_error"] for m in ("2", "4", "8")]
    bar = bars["Table II: teacher linear tracking ≤ 1.1× today's shipped teacher"]
    assert bar["measured"] == " / ".join(f"{v:.3f}" for v in lin)
    assert bar["holds"] == all(v <= 1.1 * r for v, r in zip(lin, family_check.SHIPPED_TEACHER_LIN))
    tilt = bars["Table II: teacher tilt ≤ 5°"]
    assert tilt["holds"] == all(teacher["per_mass"][m]["payload_tilt_deg"] <= 5
                                for m in ("2", "4", "8"))
    assert "verdict" in (checked / "verdict.md").read_text().lower()


def test_the_team_bars_read_every_team_cell(checked):
    rows = json.loads((checked / "teams" / "scalability.json").read_text())["rows"]
    big = [r for r in rows if r["sweep"] == "mass" and r["robots"] in (3, 4)]
    assert len(big) == 4  # 3 and 4 robots x 12 and 28 kg
    bars = {b["bar"]: b for b in json.loads((checked / "verdict.json").read_text())}
    alignment = bars["teams of 3-4, long box, 12-28 kg: alignment ≥ 0.70"]
    assert alignment["holds"] == all(r["intent_alignment"] >= 0.70 for r in big)
    assert alignment["measured"].count("kg") == 4
    pair = [b for b in bars if b.startswith("two robots, long box, 8 kg")]
    assert len(pair) == 2 and all(bars[b]["holds"] is None for b in pair)
    assert not any(b.startswith("impedance-leader") for b in bars)  # partners not asked


def test_a_second_check_into_the_same_folder_reuses_it_only_for_the_same_files(checked):
    again = _run("--steps", "table2,teams,pair", "--episodes", "1", "--table2-episodes", "1",
                 "--seconds", "1", "--masses", "12,28", "--out", str(checked), timeout=120)
    assert again.returncode == 0 and "table2 ..." not in again.stdout  # nothing rerun
    other = _run("--student", "artifacts/student/v2/student.onnx", "--out", str(checked))
    assert other.returncode == 2 and "another student" in other.stderr
    assert "Traceback" not in other.stderr


def test_the_partner_bars_compare_the_student_with_the_teacher_per_partner():
    def row(method, partner, error, lin, force):
        return {"method": method, "partner": partner, "force_est_error": error,
                "lin_tracking_error": lin, "leader_force_mean_n": force}

    rows = [row("paint_8", "scripted", 2.0, 0.09, 24.0),
            row("teacher", "scripted", None, 0.07, 24.0)]
    for partner, error, lin in (("impedance-leader", 2.5, 0.12), ("human-walker", 2.7, 0.14),
                                ("robot-leader", 3.0, 0.10)):
        rows += [row("paint_8", partner, error, lin, 10.5),
                 row("teacher", partner, None, 0.1, 10.0)]
    bars = {b["bar"]: b["holds"] for b in family_check._partner_bars(rows)}
    assert bars["impedance-leader: student's online force error ≤ 1.3× with scripted"]  # 1.25×
    assert not bars["human-walker: student's online force error ≤ 1.3× with scripted"]  # 1.35×
    assert bars["robot-leader: student lin_tracking_error ≤ 1.3× the teacher's"]  # 1.0×
    assert not bars["human-walker: student lin_tracking_error ≤ 1.3× the teacher's"]  # 1.4×
    assert bars["impedance-leader: student leader_force_mean_n ≤ 1.1× the teacher's"]  # 1.05×


def test_a_gated_familys_partner_teacher_is_the_partner_steps_teacher(tmp_path):
    import argparse
    args = argparse.Namespace(out=tmp_path, student="s.onnx", estimator="e.onnx",
                              teacher="t.onnx", partner_teacher="p.onnx", episodes=16,
                              seconds=20.0, workers=2, table2_episodes=64, masses=[12.0])
    steps = family_check.commands(args)
    partners = steps["partners"][0]
    assert partners[partners.index("--teacher") + 1] == "p.onnx"
    assert steps["table2"][0][steps["table2"][0].index("--policy") + 1] == "teacher:t.onnx"
    args.partner_teacher = None
    partners = family_check.commands(args)["partners"][0]
    assert partners[partners.index("--teacher") + 1] == "t.onnx"


@pytest.mark.parametrize("argv, named", [
    (("--episodes", "0"), "--episodes"), (("--steps", "teams,nope"), "'nope'"),
    (("--masses", "12,abc"), "--masses"), (("--teacher", "/no/teacher.onnx"), "--teacher"),
    (("--partner-teacher", "/no/expert.onnx"), "--partner-teacher"),
    (("--seconds", "-1"), "--seconds")])
def test_bad_options_name_the_value_and_exit_2(argv, named, tmp_path):
    result = _run(*argv, "--out", str(tmp_path / "x"), timeout=60)
    assert result.returncode == 2 and named in result.stderr
    assert "Traceback" not in result.stderr


DEPLOY = ("policy: teacher:artifacts/teacher/latched/teacher.onnx\n"
          "estimator: artifacts/estimator/estimator.onnx\nlatched_estimator: analytic:4\n"
          "env: {wrench_lowpass_s: 0.1, oscillation_lowpass_s: 1.0}\n")


def test_a_deployed_family_is_measured_by_eval_cells_of_its_config(tmp_path):
    """``--deploy FILE``: the family's cells are ``paint-data eval --config FILE``; its Table
    II bar reads the deployed cell, and the check records the files the config names."""
    deploy = tmp_path / "deploy.yaml"
    deploy.write_text(DEPLOY)
    out = tmp_path / "check"
    result = _run("--deploy", str(deploy), "--steps", "table2,pair", "--episodes", "1",
                  "--table2-episodes", "1", "--seconds", "1", "--workers", "2",
                  "--out", str(out))
    assert result.returncode == 0, result.stderr[-2000:]
    family = json.loads((out / "table2" / "student" / "metrics.json").read_text())
    assert "latched-estimator:analytic:4" in family["policy"]
    bars = {b["bar"]: b for b in json.loads((out / "verdict.json").read_text())}
    lin = [family["per_mass"][m]["lin_tracking_error"] for m in ("2", "4", "8")]
    bar = bars["Table II: student linear tracking ≤ 1.1× today's shipped student"]
    assert bar["measured"] == " / ".join(f"{v:.3f}" for v in lin)
    record = json.loads((out / "check.json").read_text())
    assert record["paths"]["latched_estimator"] == "analytic:4"
    assert len(record["estimator"]) == 64  # the estimator file's hash


def test_a_deployed_familys_cells_become_the_verdicts_rows(tmp_path):
    """The cells' metrics.json (here written by hand, two masses each) are read into the rows
    the team, partner and large-team bars read."""
    import argparse

    args = argparse.Namespace(out=tmp_path, deploy=tmp_path / "d.yaml",
                              teacher="artifacts/teacher/teacher.onnx", episodes=16,
                              table2_episodes=64, seconds=20.0, masses=[12.0, 28.0])
    cells = family_check.deploy_cells(args)
    assert set(cells) == set(family_check.STEPS)
    assert all("--config" in c or "teacher:artifacts/teacher/teacher.onnx" in c
               for step in cells.values() for c in step.values())
    for k, folder in enumerate(f for step in ("teams", "partners", "large_teams")
                               for f in cells[step]):
        (tmp_path / folder).mkdir(parents=True)
        metrics = {"intent_alignment": 0.5 + k / 100, "success_rate": 1.0,
                   "internal_force_share": 0.5, "force_est_error": 2.0,
                   "lin_tracking_error": 0.1, "leader_force_mean_n": 10.0,
                   "payload_tilt_deg": 3.0, "spacing_cov": 0.05}
        (tmp_path / folder / "metrics.json").write_text(json.dumps(
            {"per_mass": {"12": metrics, "28": {**metrics, "intent_alignment": 0.9}}}))
    outputs = family_check.read_deploy_outputs(tmp_path, args)
    assert set(outputs) == {"teams", "partners", "large_teams"}
    rows = outputs["teams"][0]["rows"]
    shapes = {(r["payload"], r["robots"]) for r in rows if r["sweep"] == "geometry"}
    assert shapes == {(g, r) for g in family_check.GEOMETRIES for r in (3, 4)}
    assert {r["robots"] for r in rows if r["sweep"] == "mass"} == {1, 2, 3, 4}
    partners = outputs["partners"][0]
    assert {(r["method"], r["partner"], r["terrain"]) for r in partners} == {
        (who, p, t) for who in (family_check.DEPLOYED, "teacher")
        for p in family_check.PARTNERS for t in family_check.PARTNER_TERRAINS}
    bars = family_check.verdict(outputs, family_check.DEPLOYED)
    one = next(b for b in bars if b["bar"].startswith("one robot degrades"))
    assert one["holds"] is False  # 0.9 at 28 kg against 0.5x at 12 kg: it does not degrade
    assert sum(b["bar"].startswith(("beam", "table")) for b in bars) == 4


def test_a_deploy_file_without_an_estimator_is_refused_with_one_line(tmp_path):
    deploy = tmp_path / "deploy.yaml"
    deploy.write_text("policy: teacher:artifacts/teacher/teacher.onnx\n")
    result = _run("--deploy", str(deploy), "--out", str(tmp_path / "x"), timeout=60)
    assert result.returncode == 2 and "must name a policy and an estimator" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "x").exists()
