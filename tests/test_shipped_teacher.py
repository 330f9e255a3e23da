"""The teacher shipped in artifacts/teacher loads, matches the default environment, and its
model card states how it was made."""

from pathlib import Path

import numpy as np
import pytest

from paint_data.formats.policy_file import file_sha256, read_spec
from paint_data.policies import make_policy
from paint_data.sim.env import EnvConfig, TransportEnv

SHIPPED = Path(__file__).resolve().parent.parent / "artifacts" / "teacher"


@pytest.mark.skipif(not (SHIPPED / "teacher.onnx").exists(), reason="no teacher shipped")
def test_shipped_teacher_loads_acts_and_is_documented():
    spec = read_spec(SHIPPED / "teacher.onnx")
    assert spec.kind == "teacher" and spec.history == EnvConfig().history
    assert spec.produced_by.startswith("paint-data train-teacher")
    card = (SHIPPED / "MODEL_CARD.md").read_text()
    assert spec.produced_by in card and file_sha256(SHIPPED / "teacher.onnx") in card
    env = TransportEnv(EnvConfig(num_envs=2))
    policy = make_policy(f"teacher:{SHIPPED / 'teacher.onnx'}", env)
    obs = env.reset(seed=0)
    for _ in range(10):
        action = policy.act(obs)
        assert action.shape == (2, 9) and np.all(np.abs(action) <= 1)
        obs, *_ = env.step(action)


ESTIMATOR = SHIPPED.parent / "estimator"


@pytest.mark.skipif(not (ESTIMATOR / "estimator.onnx").exists(), reason="no estimator shipped")
def test_shipped_estimator_tracks_the_true_wrench_with_the_teacher_in_the_loop():
    """Closed loop, the teacher acting on the estimate: the estimate stays within a few N."""
    from paint_data.eval.metrics import episode_metrics
    from paint_data.eval.rollout import rollout
    from paint_data.formats.estimator_file import read_estimator_spec
    from paint_data.policies.estimated import with_estimator

    path = ESTIMATOR / "estimator.onnx"
    spec = read_estimator_spec(path)
    card = (ESTIMATOR / "MODEL_CARD.md").read_text()
    assert spec.kind == "mlp" and spec.history == 8 and file_sha256(path) in card
    config = EnvConfig(num_envs=4, episode_seconds=6.0, auto_reset=False, mass_range_kg=None)
    env = TransportEnv(config)
    policy = with_estimator(make_policy(f"teacher:{SHIPPED / 'teacher.onnx'}", env), path, env)
    traj = rollout(env, policy, seed=3)
    metrics = episode_metrics(traj, env.dt)
    assert metrics["force_est_error"] < 3.0 and metrics["torque_est_error"] < 1.0, metrics
    assert metrics["fall_rate"] == 0.0
    # it goes where it is pushed; the gripper it holds the payload with rides ~0.8 m ahead
    assert metrics["base_alignment"] > 0.9, metrics
    assert 0.6 < traj.ee_offset[..., 0].mean() < 1.0
    assert metrics["intent_alignment"] < metrics["alignment_ceiling"] + 0.1, metrics
