"""A latched pair of teachers: one file, two teachers switched per robot by the oscillation
latch (paint_data.models.latched_pair, ``paint-data latched-teacher``); the shipped pair and
the one network trained for both sides of the latch."""

from pathlib import Path

import numpy as np
import pytest
from cli_run import run

from paint_data.errors import ConfigError
from paint_data.formats.policy_file import LATCH_INPUT, read_spec
from paint_data.models.latched_pair import write_latched_pair
from paint_data.policies import make_policy
from paint_data.policies.estimated import with_estimator
from paint_data.sim.env import EnvConfig, TransportEnv

ROOT = Path(__file__).resolve().parents[1]
OPEN, LATCHED = (ROOT / "artifacts" / "teacher" / "teacher.onnx",
                 ROOT / "artifacts" / "teacher" / "v2" / "teacher.onnx")
LATCH = dict(wrench_lowpass_s=0.25, oscillation_lowpass_s=1.0)


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    return write_latched_pair(OPEN, LATCHED, tmp_path_factory.mktemp("pair") / "pair.onnx",
                              produced_by="pytest")


def test_the_pair_acts_as_its_open_teacher_until_the_latch_trips_then_as_the_other(pair):
    env = TransportEnv(EnvConfig(num_envs=4, episode_seconds=1.0, **LATCH))
    obs = env.reset(seed=0)
    assert obs[LATCH_INPUT].shape == (4, 1) and not obs[LATCH_INPUT].any()
    policies = [make_policy(f"teacher:{path}", env) for path in (pair, OPEN, LATCHED)]
    obs = {**obs, LATCH_INPUT: np.array([[0], [1], [0], [1]], dtype=np.float32)}
    both, first, second = (p.distribution(obs) for p in policies)
    for k in range(2):  # mean and std
        np.testing.assert_allclose(both[k][[0, 2]], first[k][[0, 2]], atol=1e-5)
        np.testing.assert_allclose(both[k][[1, 3]], second[k][[1, 3]], atol=1e-5)
    assert np.abs(first[0] - second[0]).max() > 1e-2  # two different teachers
    spec = read_spec(pair)
    assert spec.inputs[LATCH_INPUT] == 1 and spec.metrics["latched_teacher"] == str(LATCHED)


def test_a_latch_aware_teacher_may_be_a_side_and_reads_the_latch(tmp_path):
    """The latched side may itself read ``wrench_latched`` (artifacts/teacher/latch_aware):
    where the latch has tripped the pair acts as that file given the latch."""
    aware = ROOT / "artifacts" / "teacher" / "latch_aware" / "teacher.onnx"
    pair = write_latched_pair(OPEN, aware, tmp_path / "pair.onnx", produced_by="pytest")
    assert list(read_spec(pair).inputs) == ["policy", "wrench", LATCH_INPUT]
    env = TransportEnv(EnvConfig(num_envs=4, episode_seconds=1.0, **LATCH))
    obs = env.reset(seed=0)
    obs = {**obs, LATCH_INPUT: np.array([[0], [1], [0], [1]], dtype=np.float32)}
    both, first, second = (make_policy(f"teacher:{path}", env).distribution(obs)
                           for path in (pair, OPEN, aware))
    np.testing.assert_allclose(both[0][[0, 2]], first[0][[0, 2]], atol=1e-5)
    np.testing.assert_allclose(both[0][[1, 3]], second[0][[1, 3]], atol=1e-5)
    opened = {**obs, LATCH_INPUT: np.zeros((4, 1), dtype=np.float32)}
    unlatched = make_policy(f"teacher:{aware}", env).distribution(opened)[0]
    assert np.abs(unlatched[[1, 3]] - second[0][[1, 3]]).max() > 1e-3  # it reads the bit


def test_a_driving_estimate_hands_the_pair_its_own_latch():
    """With an estimate in the loop the policy reads the estimate's latch (the estimate is
    what the robot feels), not the true wrench's: in a team of two on the long box it trips
    within the second."""
    from dataclasses import replace

    base = EnvConfig()
    env = TransportEnv(EnvConfig(num_envs=2, episode_seconds=1.0, robots=2, mass_range_kg=None,
                                 payload=replace(base.payload, preset="long", mass_kg=12.0),
                                 **LATCH))
    seen, teacher = [], make_policy(f"teacher:{OPEN}", env)

    class Recorder:
        name, uses_privileged = "recorder", True

        def reset(self, env_ids):
            pass

        def act(self, obs):
            seen.append(obs[LATCH_INPUT][:, 0].copy())
            return teacher.act(obs)

    policy = with_estimator(Recorder(), "analytic:4", env)
    obs = env.reset(seed=0)
    for _ in range(env.config.max_steps):
        obs = env.step(policy.act(obs))[0]
        np.testing.assert_array_equal(seen[-1], policy.latched)
    assert not seen[0].any() and seen[-1].all()


def test_pairs_and_their_files_are_refused_with_one_line(pair, tmp_path):
    with pytest.raises(ConfigError, match="single teachers"):
        write_latched_pair(pair, OPEN, tmp_path / "p.onnx")
    result = run("eval", "--policy", f"teacher:{pair}", "--episodes", "1", "--masses", "2")
    assert result.returncode == 2 and "oscillation_lowpass_s" in result.stderr
    result = run("latched-teacher", "--open", str(OPEN), "--latched",
                 str(tmp_path / "missing.onnx"), "--out", str(tmp_path / "p.onnx"))
    assert result.returncode == 2 and "missing.onnx" in result.stderr
    result = run("latched-teacher", "--open", str(OPEN), "--latched", str(LATCHED), "--out",
                 str(tmp_path / "p.txt"))
    assert result.returncode == 2 and ".onnx" in result.stderr
    result = run("latched-teacher", "--open", str(OPEN), "--latched", str(LATCHED), "--out",
                 str(tmp_path / "p.onnx"))
    assert result.returncode == 0 and read_spec(tmp_path / "p.onnx").produced_by.startswith(
        "paint-data latched-teacher")


SHIPPED = ROOT / "artifacts" / "teacher"


@pytest.mark.parametrize("name, command", [("latched", "paint-data latched-teacher"),
                                           ("latch_aware", "paint-data train-teacher")])
def test_the_shipped_latch_teachers_are_documented_and_run_with_their_settings(name, command):
    """The tenth probe's pair and the eleventh probe's one network: each card names its
    file's sha256 and the command its spec records, and the file runs with its deploy.yaml."""
    import json

    from paint_data.formats.policy_file import file_sha256

    folder = SHIPPED / name
    path = folder / "teacher.onnx"
    spec, card = read_spec(path), (folder / "MODEL_CARD.md").read_text()
    assert spec.produced_by.startswith(command) and spec.produced_by in card
    assert spec.inputs[LATCH_INPUT] == 1 and file_sha256(path) in card
    if name == "latched":
        team = folder / "team_teacher.onnx"
        assert spec.metrics["latched_teacher_sha256"] == file_sha256(team) in card
        assert read_spec(team).produced_by in card and file_sha256(OPEN) in card
    result = run("eval", "--policy", f"teacher:{path}", "--estimator", "analytic:4", "--config",
                 str(folder / "deploy.yaml"), "--episodes", "1", "--masses", "2",
                 "--episode-seconds", "2", "--json")
    assert result.returncode == 0, result.stderr
    metrics = json.loads(result.stdout)["per_mass"]["2"]
    assert metrics["fall_rate"] == 0.0 and metrics["lin_tracking_error"] < 0.3
