"""The shipped family for teams and partners (artifacts/family/, issue 30's twelfth probe):
its files are the ones its card names, and its deploy.yaml runs them as one eval config."""

import json
from pathlib import Path

from cli_run import run

from paint_data.formats.estimator_file import read_estimator_spec
from paint_data.formats.policy_file import LATCH_INPUT, file_sha256, read_spec

ROOT = Path(__file__).resolve().parents[1]
FAMILY = ROOT / "artifacts" / "family"


def test_the_card_names_every_file_and_the_pair_is_made_of_the_shipped_teachers():
    card = (FAMILY / "MODEL_CARD.md").read_text()
    teacher, estimator = FAMILY / "teacher.onnx", FAMILY / "estimator.onnx"
    spec = read_spec(teacher)
    assert spec.inputs[LATCH_INPUT] == 1 and spec.produced_by in card
    assert file_sha256(teacher) in card and file_sha256(estimator) in card
    assert spec.metrics["open_teacher_sha256"] == \
        file_sha256(ROOT / "artifacts" / "teacher" / "teacher.onnx")
    assert spec.metrics["latched_teacher_sha256"] == \
        file_sha256(ROOT / "artifacts" / "teacher" / "latch_aware" / "teacher.onnx")
    estimator_spec = read_estimator_spec(estimator)
    assert estimator_spec.kind == "mlp" and estimator_spec.history == 8
    assert "pipelines/partner_estimator.py" in card


def test_deploy_yaml_runs_the_family_on_its_estimates():
    result = run("eval", "--config", str(FAMILY / "deploy.yaml"), "--episodes", "1",
                 "--masses", "2", "--episode-seconds", "2", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["policy"].endswith("+estimator:estimator.onnx+latched-estimator:analytic:4")
    metrics = out["per_mass"]["2"]
    assert metrics["fall_rate"] == 0.0 and metrics["lin_tracking_error"] < 0.3
    assert metrics["force_est_error"] < 5.0  # the learned estimate drives the robot alone
