"""pipelines/large_teams.py: six and eight robots, for real at a tiny budget, and its bad input."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest
from cli_run import pipeline_refuses, run_in_process

ROOT = Path(__file__).resolve().parents[1]
PIPELINE = [sys.executable, "pipelines/large_teams.py"]


def test_one_row_per_method_payload_team_and_mass(tmp_path):
    done = subprocess.run(PIPELINE + ["--robots", "6,8", "--payloads", "beam", "--masses", "40",
                                      "--methods", "damped_arm,teacher_leader", "--episodes",
                                      "1", "--seconds", "2", "--workers", "2", "--out",
                                      str(tmp_path)],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    with open(tmp_path / "large_teams.csv") as stream:
        rows = list(csv.DictReader(stream))
    assert [(r["method"], r["payload"], r["robots"]) for r in rows] == [
        ("damped_arm", "beam", "6"), ("damped_arm", "beam", "8"),
        ("teacher_leader", "beam", "6"), ("teacher_leader", "beam", "8")]
    for row in rows:  # every robot of the team is in the falls and the spacing
        assert len(row["falls_per_robot"].split(";")) == int(row["robots"])
        assert 0 < float(row["spacing_cov"]) < 1 and -1 <= float(row["intent_alignment"]) <= 1
    assert json.loads((tmp_path / "large_teams.json").read_text())["episodes"] == 1
    table = (tmp_path / "large_teams.md").read_text()
    assert "| damped_arm | beam | 8 | 40 |" in table and "Teams of 6, 8 robots" in table
    report = run_in_process("report", str(tmp_path), "--out", str(tmp_path / "report.html"))
    assert report.returncode == 0, report.stderr  # the reproduction's report reads it too
    assert "Teams of 6 and 8" in (tmp_path / "report.html").read_text()


@pytest.mark.parametrize("option,value", [("--robots", "5"), ("--robots", "six"),
                                          ("--payloads", "desk"), ("--methods", "paint_9"),
                                          ("--masses", "-2"), ("--episodes", "0"),
                                          ("--seconds", "-1"), ("--grasp-time-constant", "5"),
                                          ("--workers", "0"), ("--student", "no/such.onnx")])
def test_bad_input_is_one_line_and_exit_2(tmp_path, option, value):
    pipeline_refuses("large_teams.py", option, value, tmp_path / "out")
