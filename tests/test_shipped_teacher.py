"""The teacher shipped in artifacts/teacher loads, matches the default environment, and its
model card states how it was made."""

from pathlib import Path

import numpy as np
import pytest

from paint_data.policies import make_policy
from paint_data.policies.exported import file_sha256, read_spec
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
