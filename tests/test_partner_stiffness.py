"""pipelines/partner_stiffness.py: a stiffer leader, for real at a tiny budget, and its bad
input."""

import csv
import subprocess
import sys
from pathlib import Path

import pytest
from cli_run import pipeline_refuses

from paint_data.errors import ConfigError
from paint_data.sim.leaders import leader_stiffness_range

ROOT = Path(__file__).resolve().parents[1]
PIPELINE = [sys.executable, "pipelines/partner_stiffness.py"]


def test_the_stiffness_range_is_the_kinds_scaled():
    assert leader_stiffness_range("impedance-leader") == (30, 90)
    assert leader_stiffness_range("robot-leader", 10.0) == (900.0, 1500.0)
    with pytest.raises(ConfigError, match="scripted"):
        leader_stiffness_range("scripted")


def test_one_row_per_scale_and_method_on_the_same_seeds(tmp_path):
    done = subprocess.run(PIPELINE + ["--scales", "1,8", "--methods", "admittance,damped_arm",
                                      "--episodes", "2", "--seconds", "3", "--out",
                                      str(tmp_path)],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    with open(tmp_path / "partner_stiffness.csv") as stream:
        rows = list(csv.DictReader(stream))
    assert [(r["scale"], r["method"]) for r in rows] == [
        ("1.0", "admittance"), ("1.0", "damped_arm"), ("8.0", "admittance"),
        ("8.0", "damped_arm")]
    assert [float(r["stiffness_low_N_per_m"]) for r in rows] == [30, 30, 240, 240]
    assert all(float(r["leader_force_mean_n"]) > 0 for r in rows)
    # a stiffer leader pulls harder for the same hidden path
    assert float(rows[2]["leader_force_mean_n"]) > float(rows[0]["leader_force_mean_n"])
    table = (tmp_path / "partner_stiffness.md").read_text()
    assert "| 8 | 240-720 | admittance |" in table
    assert (tmp_path / "partner_stiffness.png").stat().st_size > 10_000


@pytest.mark.parametrize("option,value", [("--scales", "stiff"), ("--scales", "0"),
                                          ("--methods", "paint_9"), ("--partner", "scripted"),
                                          ("--mass", "-2"), ("--episodes", "0"),
                                          ("--seconds", "-1"), ("--student", "no/such.onnx")])
def test_bad_input_is_one_line_and_exit_2(tmp_path, option, value):
    pipeline_refuses("partner_stiffness.py", option, value, tmp_path / "out")


def test_a_stiffness_range_draws_each_episodes_factor_within_it():
    import numpy as np

    from paint_data.sim.leaders import LeaderConfig, sample_leader_plans

    rngs = [np.random.default_rng(seed) for seed in range(64)]
    plans = sample_leader_plans(LeaderConfig(kind="impedance-leader",
                                             stiffness_scale_range=(1.0, 16.0)), 20.0, 0.02, rngs)
    k = plans.gains[:, 0]
    assert 30 <= k.min() and k.max() <= 90 * 16 and k.max() > 4 * 90  # spans the range
    fixed = sample_leader_plans(LeaderConfig(kind="impedance-leader", stiffness_scale_range=(
        3.0, 3.0)), 20.0, 0.02, [np.random.default_rng(seed) for seed in range(64)])
    assert 90 <= fixed.gains[:, 0].min() and fixed.gains[:, 0].max() <= 270
    for bad in ((0.0, 2.0), (4.0, 2.0), (1.0, 200.0), "stiff"):
        with pytest.raises(ConfigError, match="stiffness_scale_range"):
            LeaderConfig(kind="impedance-leader", stiffness_scale_range=bad)
