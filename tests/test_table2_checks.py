"""The Table II pipeline's claim checks (near-best, history ablation, DAgger) on hand-built
results, so the verdicts it prints are known to follow from the numbers."""

import importlib.util
from pathlib import Path

import pytest

spec = importlib.util.spec_from_file_location(
    "table2", Path(__file__).parents[1] / "pipelines" / "table2.py")
table2 = importlib.util.module_from_spec(spec)
spec.loader.exec_module(table2)


def _result(value: float, se: float, stages: dict | None = None) -> dict:
    per_mass = {m: {metric: value for metric in table2.METRICS} for m in table2.MASSES}
    per_mass_se = {m: {metric: se for metric in table2.METRICS} for m in table2.MASSES}
    out = {"per_mass": per_mass, "per_mass_se": per_mass_se}
    if stages:
        out["stages"] = stages
    return out


def test_near_best_uses_two_standard_errors_of_the_difference():
    results = {"pure_rl_4": _result(0.100, 0.005), "paint_8": _result(0.110, 0.005),
               "teacher": _result(0.01, 0.001)}
    notes = table2.checks(results)
    row = next(line for line in notes.splitlines() if line.startswith("| lin_tracking_error"))
    # gap 0.010 <= 2 * sqrt(2) * 0.005 = 0.014; the teacher is not ranked
    assert "near-best: 0.110 vs Pure RL-4 0.100" in row
    results["paint_8"] = _result(0.120, 0.005)  # gap 0.020 > 0.014
    row = next(line for line in table2.checks(results).splitlines()
               if line.startswith("| lin_tracking_error"))
    assert "not near-best" in row
    # alignment is ranked the other way: the higher value is best
    row = next(line for line in table2.checks(results).splitlines()
               if line.startswith("| base_alignment"))
    assert row.count("best: 0.120 (next: Pure RL-4 0.100)") == 3


def test_history_ablation_and_dagger_rows():
    stage = _result(0.3, 0.01)
    results = {"paint_1": _result(0.150, 0.002), "paint_4": _result(0.120, 0.002),
               "paint_8": _result(0.110, 0.002, stages={"offline": stage, "dagger_1": stage})}
    notes = table2.checks(results)
    assert "## History ablation (H = 1, 4, 8)" in notes
    assert "-0.030 ± 0.006, -0.010 ± 0.006" in notes
    assert "| PAINT-8 | offline | 0.300 / 0.300 |" in notes
    assert "| PAINT-8 | dagger_1 |" in notes


def test_stage_files_are_ordered_by_round(tmp_path):
    for name in ("student_offline", "student_dagger_10", "student_dagger_2", "student"):
        (tmp_path / f"{name}.onnx").write_bytes(b"")
    assert [s for s, _ in table2._stage_files(tmp_path)] == ["offline", "dagger_2", "dagger_10"]


def test_stage_files_skip_a_missing_offline_student(tmp_path):
    (tmp_path / "student_dagger_1.onnx").write_bytes(b"")
    assert [s for s, _ in table2._stage_files(tmp_path)] == ["dagger_1"]


def test_admittance_is_a_reference_row_and_legs_tables_have_no_paper_columns():
    """Admittance reads the true wrench: shown, not ranked (PAINT-8 is best here although
    admittance is lower); a legs table has no paper numbers beside ours."""
    results = {"admittance": _result(0.05, 0.001), "pure_rl_4": _result(0.200, 0.005),
               "paint_8": _result(0.100, 0.005)}
    row = next(line for line in table2.checks(results).splitlines()
               if line.startswith("| lin_tracking_error"))
    assert row.count("best: 0.100 (next: Pure RL-4 0.200)") == 3
    _, arm_md, _ = table2.tables({"paint_8": _result(0.1, 0.01)})
    _, legs_md, legs_page = table2.tables({"paint_8": _result(0.1, 0.01)}, paper_columns=False)
    assert "(ours / paper)" in arm_md and "(0.119 / 0.135 / 0.202)" in arm_md
    assert "paper" not in legs_md.splitlines()[0] and "(0.119" not in legs_md
    assert "in parentheses" not in legs_page


def test_the_dataset_and_teacher_must_match_the_embodiment(tmp_path):
    """`--embodiment legs` with the arm teacher (or an arm dataset) names the mismatch."""
    import json
    from types import SimpleNamespace

    root = Path(__file__).parents[1]
    dataset = tmp_path / "ds"
    (dataset / "meta").mkdir(parents=True)
    (dataset / "meta" / "info.json").write_text(json.dumps({"robot_type": "spot_legs"}))
    legs_teacher = root / "artifacts" / "legs" / "teacher" / "teacher.onnx"
    arm_teacher = root / "artifacts" / "teacher" / "teacher.onnx"
    args = SimpleNamespace(dataset=str(dataset), teacher=str(legs_teacher), embodiment="legs")
    assert table2._embodiment_mismatch(args) is None
    args.teacher = str(arm_teacher)
    assert "made for the 'arm' embodiment" in table2._embodiment_mismatch(args)
    args.embodiment, args.teacher = "arm", str(arm_teacher)
    assert "--dataset" in table2._embodiment_mismatch(args)
    args.dataset = str(tmp_path / "missing")
    assert "not a LeRobot dataset" in table2._embodiment_mismatch(args)


def test_force_est_stages_are_the_in_loop_estimator_then_each_dagger_round(tmp_path):
    for name in ("force_estimator", "estimator_online", "force_estimator_dagger_2",
                 "force_estimator_dagger_1", "force_estimator_dagger_3"):
        (tmp_path / f"{name}.onnx").write_bytes(b"")
    for k in (1, 2):  # round 3's estimator is missing: an unfinished round is no stage
        (tmp_path / f"estimator_dagger_{k}").mkdir()
        (tmp_path / f"estimator_dagger_{k}" / "estimator.onnx").write_bytes(b"")
    stages = table2._force_est_stages(tmp_path)
    assert [s for s, _, _ in stages] == ["in_loop", "dagger_1", "dagger_2"]
    assert stages[0][1] == f"student:{tmp_path / 'force_estimator.onnx'}"
    assert stages[2][2] == tmp_path / "estimator_dagger_2" / "estimator.onnx"


def test_force_est_dagger_stages_show_their_online_force_error():
    results = {"paint_8": _result(0.1, 0.01),
               "force_est_4": {**_result(0.2, 0.01), "stages": {"in_loop": _result(0.3, 0.01)}}}
    row = next(line for line in table2.checks(results).splitlines()
               if line.startswith("| Force Est.-4 | in_loop |"))
    assert "0.300 / 0.300 (est. 0.30 N)" in row


@pytest.mark.parametrize("flag", ["--estimator-dagger-rounds", "--estimator-refits",
                                  "--refit-episodes"])
def test_negative_round_counts_are_refused_with_exit_2(tmp_path, flag):
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, str(Path(table2.__file__)), "--dataset", str(tmp_path), "--teacher",
         "artifacts/teacher/teacher.onnx", "--out", str(tmp_path / "out"), flag, "-1"],
        capture_output=True, text=True, cwd=Path(__file__).parents[1])
    assert done.returncode == 2
    assert f"{flag} must be >=" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "out").exists()


def test_stage_runs_evaluate_paint_students_bare_and_force_est_rounds_with_their_estimator(
        tmp_path):
    (tmp_path / "student_offline.onnx").write_bytes(b"")
    assert table2._stage_runs("paint_8", tmp_path) == [
        ("offline", f"student:{tmp_path / 'student_offline.onnx'}", None)]
    (tmp_path / "force_estimator.onnx").write_bytes(b"")
    (tmp_path / "estimator_online.onnx").write_bytes(b"")
    assert table2._stage_runs("force_est_4", tmp_path) == []  # no round yet: the row itself
    (tmp_path / "force_estimator_dagger_1.onnx").write_bytes(b"")
    (tmp_path / "estimator_dagger_1").mkdir()
    (tmp_path / "estimator_dagger_1" / "estimator.onnx").write_bytes(b"")
    assert [(s, e) for s, _, e in table2._stage_runs("force_est_4", tmp_path)] == [
        ("in_loop", str(tmp_path / "estimator_online.onnx")),
        ("dagger_1", str(tmp_path / "estimator_dagger_1" / "estimator.onnx"))]
    assert table2._stage_runs("bc_4", tmp_path) == []
