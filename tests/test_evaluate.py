"""Closed-loop evaluation (paint_data/eval/evaluate.py): Table II metrics per payload mass."""

from paint_data.eval.evaluate import evaluate
from paint_data.sim.env import EnvConfig


def test_eval_reports_table_two_metrics_per_mass(tmp_path):
    result = evaluate("admittance", EnvConfig(episode_seconds=2.0), masses=(2.0, 4.0),
                      episodes=2, out=tmp_path)
    assert list(result["per_mass"]) == ["2", "4"]
    assert set(result["per_mass"]["2"]) == {
        "lin_tracking_error", "ang_tracking_error", "ee_force", "ee_torque",
        "ee_force_total", "ee_torque_total",
        "intent_alignment", "alignment_ceiling", "base_alignment", "fall_rate",
        "payload_tilt_deg"}
    assert set(result["per_mass_se"]["2"]) == set(result["per_mass"]["2"])
    assert (tmp_path / "metrics.md").read_text().count("|") > 20
    again = evaluate("admittance", EnvConfig(episode_seconds=2.0), masses=(2.0, 4.0),
                     episodes=2)
    assert again["per_mass"] == result["per_mass"]  # same seeds, same numbers
