"""The command line as a user runs it: a real subprocess, exit codes and stderr lines."""

import json
import os

import pytest
from cli_run import one_error_line as _one_error_line
from cli_run import run


@pytest.mark.parametrize("args, needles", [
    (["--terrain", "lava"], ["'lava'", "flat, rough, steps"]),
    (["--profile", "sine"], ["'sine'", "ramp-hold-ramp"]),
    (["--mass", "-1"], ["mass", "-1"]),
    (["--history", "0"], ["history", "0"]),
    (["--payload", "huge"], ["'huge'"]),
    (["--mass-range", "3"], ["--mass-range", "'3'"]),
    (["--episodes", "0"], ["--episodes"]),
    (["--no-such-flag"], ["--no-such-flag"]),
])
def test_bad_input_is_one_line_and_exit_2(args, needles, tmp_path):
    _one_error_line(run("demo", "--out", str(tmp_path), *args), *needles)
    assert not (tmp_path / "metrics.json").exists()


def test_malformed_config_file_is_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("history: [1, 2\nterrain: {kind: flat")
    _one_error_line(run("demo", "--config", str(bad)), "not valid YAML", str(bad))
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text("histroy: 4\n")
    _one_error_line(run("demo", "--config", str(unknown)), "'histroy'")
    typed = tmp_path / "typed.yaml"
    typed.write_text("noise: {arm_q_std_rad: lots}\n")
    _one_error_line(run("demo", "--config", str(typed)), "noise.arm_q_std_rad", "lots")


def test_missing_assets_are_one_line_with_the_fix(tmp_path):
    result = run("assets", "--check", env={"PAINT_DATA_CACHE": str(tmp_path / "empty")})
    _one_error_line(result, "missing", "paint-data assets")


def test_offline_download_is_one_line(tmp_path):
    offline = {"PAINT_DATA_CACHE": str(tmp_path / "cache"), "PIP_CONFIG_FILE": os.devnull,
               "PIP_INDEX_URL": "http://127.0.0.1:9/simple", "PIP_RETRIES": "0",
               "PIP_TIMEOUT": "2", "PIP_FIND_LINKS": "", "PIP_NO_CACHE_DIR": "1"}
    _one_error_line(run("assets", env=offline), "could not download judo-rai==0.1.0",
                    info_lines_allowed=True)


def test_demo_prints_metrics_and_writes_a_figure(tmp_path):
    result = run("demo", "--episodes", "2", "--episode-seconds", "2", "--out", str(tmp_path),
                 "--json", "--mass", "3")
    assert result.returncode == 0, result.stderr
    metrics = json.loads(result.stdout)
    assert metrics["policy"] == "admittance" and 0.0 <= metrics["fall_rate"] <= 1.0
    assert (tmp_path / "episode.png").stat().st_size > 20_000
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert [e["mass_kg"] for e in saved["episodes"]] == [3.0, 3.0]


def test_help_lists_the_commands():
    result = run("--help")
    assert result.returncode == 0
    for command in ("assets", "demo", "envelope", "bench"):
        assert command in result.stdout


def test_corrupt_assets_are_one_line(assets, tmp_path):
    import shutil

    cache = tmp_path / "cache"
    shutil.copytree(assets.root, cache / assets.root.name)
    onnx = cache / assets.root.name / "spot_locomotion.onnx"
    onnx.write_bytes(onnx.read_bytes()[:-10] + b"0123456789")
    result = run("assets", "--check", env={"PAINT_DATA_CACHE": str(cache)})
    _one_error_line(result, "spot_locomotion.onnx has the wrong sha256", "paint-data assets")


@pytest.mark.parametrize("args, needles", [
    (["--episodes", "0"], ["--episodes", "0"]),
    (["--formats", "csv"], ["'csv'"]),
    (["--backend", "spark"], ["'spark'"]),
    (["--policy", "teleop"], ["'teleop'"]),
    (["--workers", "0"], ["--workers"]),
    (["--resume"], ["nothing to resume"]),
])
def test_collect_bad_values_are_one_line(args, needles, tmp_path):
    _one_error_line(run("collect", "--out", str(tmp_path / "ds"), *args), *needles)


def test_collect_then_inspect_from_the_command_line(tmp_path):
    out = tmp_path / "ds"
    result = run("collect", "--out", str(out), "--episodes", "2", "--episode-seconds", "0.5",
                 "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["episodes"] == 2
    report = run("inspect", str(out), "--json")
    assert report.returncode == 0 and json.loads(report.stdout)["frames"] == 50
    (out / "meta" / "info.json").write_text("{not json")
    broken = run("inspect", str(out))
    assert broken.returncode == 2 and "info.json is not valid JSON" in broken.stderr


@pytest.mark.parametrize("args, needles", [
    (["eval", "--masses", "2,x"], ["--masses", "'2,x'"]),
    (["envelope", "--masses", "-1"], ["--masses", "'-1'"]),
    (["bench", "env", "--envs", "0"], ["--envs", "'0'"]),
    (["eval", "--policy", "teacher:/no/such.onnx"], ["/no/such.onnx", "does not exist"]),
    (["train-teacher", "--out", "x", "--iterations", "0"], ["--iterations", "0"]),
])
def test_list_and_policy_options_are_validated(args, needles):
    _one_error_line(run(*args), *needles)
