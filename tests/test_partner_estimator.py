"""pipelines/partner_estimator.py: the estimator's DAgger rounds with every partner, on a
smoke budget: each round collects every partner kind, acting on the previous round's
estimate, and trains on the datasets the recipe lists."""

import json
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "pipelines" / "partner_estimator.py"
sys.path.insert(0, str(ROOT / "pipelines"))

import partner_estimator  # noqa: E402


def test_every_round_collects_every_partner_on_the_previous_estimate_and_trains(tmp_path):
    out, data = tmp_path / "run", tmp_path / "data"
    argv = [sys.executable, str(SCRIPT), "--out", str(out), "--data", str(data),
            "--budget-scale", "0.004", "--episode-seconds", "1", "--epochs", "1"]
    result = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-2000:]
    rounds = len(partner_estimator.ROUNDS)
    for k in range(rounds):
        for kind in partner_estimator.KINDS:
            config = yaml.safe_load((partner_estimator.dataset(data, k, kind) / "meta" /
                                     "config.yaml").read_text())
            assert config["env"]["leader"]["kind"] == kind
            # round k > 0 acts on round k-1's estimate, through that round's low-pass
            spec = partner_estimator.ROUNDS[k]
            assert config["estimator"] == (str(out / f"round_{k - 1}" / "estimator.onnx")
                                           if k else None)
            assert config["env"]["wrench_lowpass_s"] == (spec["lowpass_s"] or 0.0)
        metrics = json.loads((out / f"round_{k}" / "metrics.json").read_text())
        assert metrics  # the round trained and reported its errors
    assert (out / "estimator.onnx").read_bytes() == \
        (out / f"round_{rounds - 1}" / "estimator.onnx").read_bytes()
    again = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0 and "train-estimator" not in again.stdout  # all reused


def test_a_bad_budget_is_refused_with_one_line(tmp_path):
    result = subprocess.run([sys.executable, str(SCRIPT), "--budget-scale", "0", "--out",
                             str(tmp_path / "x")], cwd=ROOT, capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 2 and "--budget-scale" in result.stderr
    assert "Traceback" not in result.stderr
