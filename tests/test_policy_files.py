"""Policy files: export, load, refuse a mismatch, act and label in collection."""

import numpy as np
import pyarrow.parquet as pq
import pytest
import torch

from paint_data.collect.run import CollectConfig, collect
from paint_data.errors import ConfigError
from paint_data.formats.policy_file import PolicySpec, export_policy, read_spec
from paint_data.policies import make_policy
from paint_data.sim.env import EnvConfig, TransportEnv


class TinyActor(torch.nn.Module):
    def __init__(self, widths, seed=0):
        super().__init__()
        torch.manual_seed(seed)
        self.net = torch.nn.Sequential(torch.nn.Linear(sum(widths), 16), torch.nn.ELU(),
                                       torch.nn.Linear(16, 9), torch.nn.Tanh())
        self.log_std = torch.nn.Parameter(torch.full((9,), -1.0))

    def forward(self, *groups):
        mean = 0.5 * self.net(torch.cat(groups, dim=-1))
        return mean, self.log_std.exp().expand_as(mean)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("policies")
    config = EnvConfig(history=4, episode_seconds=1.0)
    teacher_spec = PolicySpec.for_env(config, "teacher", produced_by="test")
    student_spec = PolicySpec.for_env(config, "student", produced_by="test")
    teacher = TinyActor([72, 3])
    student = TinyActor([72], seed=1)
    return {"config": config, "teacher_module": teacher,
            "teacher": export_policy(teacher, root / "teacher.onnx", teacher_spec),
            "student": export_policy(student, root / "student.onnx", student_spec)}


def test_exported_teacher_reproduces_the_module(files):
    env = TransportEnv(EnvConfig(num_envs=3, history=4))
    obs = env.reset(seed=0)
    policy = make_policy(f"teacher:{files['teacher']}", env)
    mean, std = policy.distribution(obs)
    with torch.no_grad():
        ref_mean, ref_std = files["teacher_module"](torch.from_numpy(obs["policy"]),
                                                   torch.from_numpy(obs["wrench"]))
    np.testing.assert_allclose(mean, ref_mean.numpy(), atol=1e-5)
    np.testing.assert_allclose(std, np.exp(-1.0), atol=1e-6)
    assert policy.uses_privileged and policy.act(obs).shape == (3, 9)
    assert read_spec(files["teacher"]).produced_by == "test"


def test_a_file_reads_the_last_h_frames_of_a_longer_history(files):
    short, long = (TransportEnv(EnvConfig(num_envs=2, history=h)) for h in (4, 8))
    obs_short, obs_long = short.reset(seed=0), long.reset(seed=0)
    for _ in range(5):
        a_short = make_policy(f"teacher:{files['teacher']}", short).act(obs_short)
        a_long = make_policy(f"teacher:{files['teacher']}", long).act(obs_long)
        np.testing.assert_allclose(a_short, a_long, atol=1e-6)
        obs_short, *_ = short.step(a_short)
        obs_long, *_ = long.step(a_long)


def test_a_mismatched_policy_file_is_refused(files, assets):
    env = TransportEnv(EnvConfig(num_envs=1, history=2))
    with pytest.raises(ConfigError, match="reads H=4 frames, more than the H=2 available"):
        make_policy(f"teacher:{files['teacher']}", env)
    env4 = TransportEnv(EnvConfig(num_envs=1, history=4))
    with pytest.raises(ConfigError, match="is a student policy, not a teacher"):
        make_policy(f"teacher:{files['student']}", env4)
    with pytest.raises(ConfigError, match="not a paint-data policy file"):
        make_policy(f"student:{assets.locomotion_onnx}", env4)
    with pytest.raises(ConfigError, match="does not exist"):
        make_policy("student:/no/such.onnx", env4)


def test_collect_with_a_student_acting_and_the_teacher_labelling(files, tmp_path):
    out = tmp_path / "dagger"
    collect(CollectConfig(out=str(out), policy=f"student:{files['student']}", episodes=2,
                          batch_size=2, env=files["config"], label_teacher=str(files["teacher"]),
                          formats=("lerobot",)))
    table = pq.read_table(sorted((out / "data").glob("*/*.parquet"))[0])
    std = np.asarray(table.column("teacher.action_std").to_pylist())
    mean = np.asarray(table.column("teacher.action_mean").to_pylist())
    acted = np.asarray(table.column("action.normalized").to_pylist())
    np.testing.assert_allclose(std, np.exp(-1.0), atol=1e-6)
    assert mean.shape == (100, 9) and not np.allclose(mean, acted)  # the student acted
    from lerobot.datasets import LeRobotDataset

    item = LeRobotDataset("paint/dagger", root=out)[10]
    np.testing.assert_allclose(item["teacher.action_mean"].numpy(), mean[10], atol=0)
    with pytest.raises(ConfigError, match="reads H=4 frames, more than the H=3 available"):
        CollectConfig(out=str(tmp_path / "bad"), policy=f"teacher:{files['teacher']}",
                      env=EnvConfig(history=3))


def test_files_embed_the_embodiment_contract_and_old_files_load_as_arm(files, tmp_path):
    from dataclasses import replace
    from pathlib import Path

    from paint_data.formats.estimator_file import read_estimator_spec
    from paint_data.policies.estimated import check_estimator
    from paint_data.sim.embodiment import ARM

    assert read_spec(files["teacher"]).contract == ARM.contract()
    artifacts = Path(__file__).resolve().parents[1] / "artifacts"
    old_policy, old_estimator = (read_spec(artifacts / "teacher" / "v1" / "teacher.onnx"),
                                 read_estimator_spec(artifacts / "estimator" / "v1" /
                                                     "estimator.onnx"))
    assert old_policy.contract is None and old_policy.embodiment is ARM  # written before
    assert old_estimator.embodiment is ARM
    assert old_policy.mismatches(EnvConfig()) == []
    check_estimator(artifacts / "estimator" / "v1" / "estimator.onnx", "drive", EnvConfig())
    for shipped in ("teacher/teacher.onnx", "student/student.onnx", "teacher/v2/teacher.onnx",
                    "student/v2/student.onnx"):  # the files shipped now, and the archived v2
        spec = read_spec(artifacts / shipped)
        assert spec.contract == ARM.contract() and spec.mismatches(EnvConfig()) == []
    check_estimator(artifacts / "estimator" / "v2" / "estimator.onnx", "drive", EnvConfig())

    config = files["config"]
    other = {**ARM.contract(), "embodiment": "legs"}
    legs = export_policy(TinyActor([72]), tmp_path / "legs.onnx",
                         replace(PolicySpec.for_env(config, "student"), contract=other))
    with pytest.raises(ConfigError, match="made for the 'legs' embodiment, the environment "
                                          "is 'arm'"):
        make_policy(f"student:{legs}", TransportEnv(replace(config, num_envs=1)))
    renamed = {**ARM.contract(), "frame_names": ["q"] * ARM.frame_dim}
    moved = export_policy(TinyActor([72]), tmp_path / "frame.onnx",
                          replace(PolicySpec.for_env(config, "student"), contract=renamed))
    with pytest.raises(ConfigError, match="its o_trans frame is"):
        make_policy(f"student:{moved}", TransportEnv(replace(config, num_envs=1)))
