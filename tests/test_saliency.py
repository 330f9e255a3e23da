"""Estimator saliency (paint_data/eval/saliency.py) with a linear estimator, whose answers are
known: the ridge ``small_estimator`` (conftest.py, H = 2) is a linear map W (3, 36) of o_trans.

For a linear map the Jacobian is W everywhere, so the position saliency of joint j for
component k is sum over the H frames of |W[k, frame, j]| * spread (the std of that input over
the run), whatever the rows averaged; the joints rank by that number.
"""

import json

import numpy as np
import pytest
from cli_run import run

from paint_data.eval.saliency import COMPONENTS, JOINTS, jacobian, saliency_run
from paint_data.formats.estimator_file import load_estimator

FRAME = 18  # o_trans frame: arm q (6), arm qd (6), previous arm command (6)
RUN = dict(episodes=2, episode_seconds=4.0)  # the command below: --episodes 2 --episode-seconds 4


def _weights(estimator):
    """(3, D) columns of the linear map: the response to each unit input."""
    d = estimator.history * FRAME
    base = estimator.predict_flat(np.zeros((1, d)))[0]
    return np.array([estimator.predict_flat(np.eye(d)[i:i + 1])[0] - base
                     for i in range(d)]).T


class RecordingEstimator:
    """The estimator file, keeping every o_trans window the policy asks it about."""

    def __init__(self, inner):
        self.inner, self.windows = inner, []

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def predict_last(self, o_trans):
        self.windows.append(np.array(o_trans[:, -self.inner.history * FRAME:], np.float64))
        return self.inner.predict_last(o_trans)


def test_jacobian_is_exact_for_a_linear_estimator(small_estimator):
    estimator = load_estimator(small_estimator)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(3, 36)) * 0.3
    jac = jacobian(estimator, x)
    unit = _weights(estimator)
    for row in jac:  # the same map at every point
        np.testing.assert_allclose(row, unit, rtol=2e-2, atol=2e-2 * np.abs(unit).max())


@pytest.fixture(scope="module")
def linear_run(small_estimator):
    """saliency_run in process on the recording estimator, and the saliency expected from W."""
    estimator = RecordingEstimator(load_estimator(small_estimator))
    result = saliency_run(estimator, **RUN)
    windows = np.concatenate(estimator.windows)  # (T * n, 36): what the rollout fed it
    spread = np.maximum(windows.std(axis=0), 1e-6)
    per_input = np.abs(_weights(estimator.inner)) * spread  # (3, 36)
    position = per_input.reshape(3, estimator.history, FRAME).sum(axis=1)[:, :6]  # (3, 6)
    return result, position


def test_position_saliency_of_a_linear_estimator_is_its_weights_times_input_spread(
        linear_run):
    result, expected = linear_run
    np.testing.assert_allclose(result["component"][:, 0], expected, rtol=1e-3)
    for k, name in enumerate(COMPONENTS):
        ranking = result["summary"]["dominant"][name]
        order = [JOINTS[j] for j in np.argsort(-expected[k])]
        assert ranking["joints_by_position_saliency"] == order, name
        share = expected[k] / expected[k].sum()
        np.testing.assert_allclose([ranking["share"][j] for j in JOINTS], share, rtol=1e-3)


def test_saliency_command_writes_figures_and_ranks_the_joints_like_the_weights(
        small_estimator, linear_run, tmp_path):
    _, expected = linear_run
    out = tmp_path / "sal"
    result = run("saliency", "--estimator", str(small_estimator), "--out", str(out),
                 "--episodes", str(RUN["episodes"]), "--episode-seconds", "4", "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert set(summary["dominant"]) == set(COMPONENTS)
    for k, name in enumerate(COMPONENTS):  # same seed and schedule as in process
        assert summary["dominant"][name]["joints_by_position_saliency"] == [
            JOINTS[j] for j in np.argsort(-expected[k])], name
    assert json.loads((out / "saliency.json").read_text())["dominant"] == summary["dominant"]
    for name in ("saliency.png", "components.png", "saliency.md"):
        assert (out / name).stat().st_size > 500
