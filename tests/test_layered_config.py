"""Configuration files mean what they say: defaults < --config file < options typed.

Every field of the environment config, nested ones too, set in one YAML file reaches the
environment through collect, eval and the trainers; a typed option overrides the file and an
option left at its default does not; the resolved config written beside a run reproduces it.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from cli_run import run_in_process

from paint_data.config import dump_config, first_difference, from_dict, merge, nest
from paint_data.eval.replay import dataset_env_config
from paint_data.models.student_config import StudentConfig
from paint_data.models.teacher_config import TEACHER_OWNED_ENV_FIELDS, TeacherConfig
from paint_data.sim.env import EnvConfig


def paint_data_cli(*args):
    """``paint-data ARGS`` in this process (paths as text)."""
    return run_in_process(*(str(a) for a in args), timeout=240)


# Every EnvConfig field away from its default (a legs team of two on the long box, stepped
# ground, an emergent leader), short enough to simulate in a test.
EVERY_ENV_FIELD = {
    "num_envs": 3,
    "history": 4,
    "episode_seconds": 0.3,
    "terrain": {"kind": "steps", "rough_amplitude_m": 0.04, "rough_wavelength_m": 0.5,
                "step_height_m": 0.03, "step_size_m": 1.5, "half_extent_m": 10.0,
                "resolution_m": 0.04, "flat_start_radius_m": 1.5, "seed": 3},
    "payload": {"preset": "long", "length_m": 1.5, "width_m": 0.4, "thickness_m": 0.05,
                "mass_kg": 6.5},
    "mass_range_kg": [3.0, 7.0],
    "profile": {"name": "sequential-steps", "force_max_n": 30.0, "torque_max_nm": 8.0,
                "zero_probability": 0.05, "saturation_probability": 0.1,
                "ramp_fraction": 0.15, "step_ramp_s": 0.4, "segment_min_s": 1.5,
                "segment_max_s": 4.0},
    "partner": {"stiffness_n_per_m": 120.0, "damping_n_s_per_m": 15.0, "weight_share": 0.4,
                "max_vertical_force_n": 100.0, "intent_reference": "handle"},
    "leader": {"kind": "human-walker", "speed_range_m_s": [0.3, 0.7],
               "segment_range_s": [1.5, 4.0], "stop_probability": 0.1, "turn_max_rad": 0.8,
               "stiffness_scale": 1.2, "stiffness_scale_range": [1.5, 3.0]},
    "rewards": {"force_tracking": 0.03, "torque_tracking": 0.02, "payload_height": -0.004,
                "joint_torque": -3.0e-09, "joint_dof": -0.0003, "action": -0.0003,
                "termination": -2000.0, "arm_posture": -0.004, "payload_tilt": -0.5,
                "force_gain_n_per_mps": 35.0, "torque_gain_nm_per_radps": 9.0,
                "sigma_force": 0.2, "sigma_torque": 0.3, "height_min_m": 0.04,
                "height_max_m": 0.3, "tilt_free_deg": 2.0},
    "noise": {"arm_q_std_rad": 0.004, "arm_qd_std_rad_s": 0.04, "force_std_n": 0.8,
              "torque_std_nm": 0.2},
    "envelope": [0.9, 0.8, 0.7, 0.9, 1.8],
    "arm_scale_rad": 0.4,
    "initial_yaw_range_rad": 1.0,
    "fall_height_m": 0.2,
    "fall_tilt_cos": 0.4,
    "drop_height_m": 0.1,
    "drop_tilt_deg": 50.0,
    "seed": 7,
    "auto_reset": False,
    "nthread": 2,
    "embodiment": "legs",
    "robots": 2,
    "team_wrench": "leader",
    "grasp_time_constant_s": 0.05,
    "team_embodiments": ["legs", "legs"],
    "critic_payload_tilt": True,
    "wrench_observation": "received",
    "wrench_lowpass_s": 0.25,
    "wrench_lowpass_order": 2,
    "wrench_lowpass_range_s": [0.25, 1.0],
    "oscillation_lowpass_s": 1.0,
    "oscillation_threshold_n": 25.0,
    "latch_probability": 0.5,
    "latched_wrench_observation": "intent",
}
# Set by a collection or evaluation itself, whatever a file says (documented on the options).
RUN_SET = {"num_envs", "auto_reset", "nthread"}


def _leaves(tree: dict, where: str = "") -> dict:
    out = {}
    for key, value in tree.items():
        path = f"{where}.{key}" if where else key
        out.update(_leaves(value, path) if isinstance(value, dict) else {path: value})
    return out


def test_the_file_sets_every_environment_field_away_from_its_default():
    defaults = _leaves(dump_config(EnvConfig()))
    given = _leaves(EVERY_ENV_FIELD)
    assert set(given) == set(defaults), "EVERY_ENV_FIELD must name every EnvConfig field"
    same = [path for path in given if given[path] == defaults[path]]
    assert same == []


def _expected_env(**run_set) -> EnvConfig:
    return replace(from_dict(EnvConfig, EVERY_ENV_FIELD), **run_set)


def _write(tmp_path: Path, data: dict, name: str = "c.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _run_with_every_field(tmp_path: Path, command: str, out: str, *args) -> Path:
    """``paint-data COMMAND --config <every field> --out tmp/OUT --policy admittance ARGS``,
    which must succeed; returns the output folder."""
    result = paint_data_cli(command, "--config", _write(tmp_path, EVERY_ENV_FIELD), "--out",
                            tmp_path / out, "--policy", "admittance", *args, "--json")
    assert result.returncode == 0, result.stderr
    return tmp_path / out


def test_every_env_field_reaches_a_collection_and_its_resolved_config_repeats_it(tmp_path):
    out = _run_with_every_field(tmp_path, "collect", "ds", "--episodes", "2", "--formats",
                                "lerobot")
    recorded = dataset_env_config(out)  # the EnvConfig the dataset's episodes ran with
    expected = _expected_env(num_envs=1, auto_reset=False, nthread=recorded.nthread)
    assert replace(recorded, nthread=expected.nthread) == expected
    info = json.loads((out / "meta" / "info.json").read_text())
    assert info["total_episodes"] == 2 and 2 <= info["total_frames"] <= 2 * 15  # 0.3 s each
    assert info["robot_type"] == "spot_legs"
    assert info["features"]["observation.state"]["shape"] == [2 * 36]  # two legs robots
    # the resolved config beside the dataset, given back, repeats the run
    written = yaml.safe_load((out / "meta" / "config.yaml").read_text())
    assert written["env"]["payload"] == {**EVERY_ENV_FIELD["payload"]}
    again = tmp_path / "again"
    result = paint_data_cli("collect", "--config", out / "meta" / "config.yaml", "--out",
                            again, "--json")
    assert result.returncode == 0, result.stderr
    for path in sorted((out / "data").glob("*/*.parquet")):
        assert path.read_bytes() == (again / path.relative_to(out)).read_bytes()


def test_every_env_field_reaches_an_evaluation(tmp_path):
    out = _run_with_every_field(tmp_path, "eval", "eval", "--masses", "5", "--episodes", "1")
    written = yaml.safe_load((out / "config.yaml").read_text())
    env = from_dict(EnvConfig, written["env"])
    expected = _expected_env(num_envs=1, nthread=env.nthread)
    assert env == expected
    assert written["masses"] == [5.0] and written["seed"] == EVERY_ENV_FIELD["seed"]
    metrics = json.loads((out / "metrics.json").read_text())
    assert "5" in metrics["per_mass"]
    assert "spacing_cov" in metrics["per_mass"]["5"]  # evaluated as the file's team of two


def test_every_env_field_reaches_the_teacher_and_student_environments(tmp_path):
    owned = {path.split(".")[0] for path in TEACHER_OWNED_ENV_FIELDS}
    owned |= {"robots", "team_embodiments"}  # a teacher trains one robot
    env_section = {k: v for k, v in EVERY_ENV_FIELD.items() if k not in owned}
    # the nested sections the teacher partly owns keep their other fields
    for section in ("terrain", "payload", "profile", "rewards"):
        own = {p.split(".")[1] for p in TEACHER_OWNED_ENV_FIELDS if p.startswith(section + ".")}
        env_section[section] = {k: v for k, v in EVERY_ENV_FIELD[section].items()
                                if k not in own}
    teacher_file = _write(tmp_path, {"iterations": 3, "envs": 4, "env": env_section},
                          "teacher.yaml")
    result = paint_data_cli("train-teacher", "--config", teacher_file, "--out",
                            tmp_path / "t", "--print-config")
    assert result.returncode == 0, result.stderr
    teacher = from_dict(TeacherConfig, yaml.safe_load(result.stdout))
    assert not (tmp_path / "t").exists()  # --print-config runs nothing
    for env in teacher.env_configs():
        got = _leaves(dump_config(env))
        for path, value in _leaves(env_section).items():
            if path == "terrain.kind":
                continue
            assert got[path] == pytest.approx(value) if isinstance(value, float) else \
                got[path] == value, path
        assert env.history == teacher.history == 8 and env.num_envs in (1, 3)
    student_file = _write(tmp_path, {"epochs": 2, "env": EVERY_ENV_FIELD}, "student.yaml")
    dataset = _small_dataset(tmp_path)
    result = paint_data_cli("train-student", "--dataset", dataset, "--out", tmp_path / "s",
                            "--config", student_file, "--print-config")
    assert result.returncode == 0, result.stderr
    student = from_dict(StudentConfig, yaml.safe_load(result.stdout))
    assert student.env == _expected_env(nthread=student.env.nthread)
    assert student.epochs == 2


def test_a_teacher_file_may_not_set_what_the_teacher_sets_itself(tmp_path):
    bad = _write(tmp_path, {"env": {"history": 4}})
    result = paint_data_cli("train-teacher", "--config", bad, "--out", tmp_path / "t")
    assert result.returncode == 2
    assert "env.history is set by the teacher config's own field 'history'" in result.stderr
    assert not (tmp_path / "t").exists()


def _small_dataset(tmp_path: Path) -> Path:
    out = tmp_path / "labelled"
    result = paint_data_cli("collect", "--out", out, "--policy", "damped-arm",
                            "--label-teacher", "artifacts/teacher/teacher.onnx", "--episodes",
                            "1", "--episode-seconds", "0.2", "--formats", "lerobot")
    assert result.returncode == 0, result.stderr
    return out


def _printed(*args) -> dict:
    result = paint_data_cli(*args, "--print-config")
    assert result.returncode == 0, result.stderr
    return yaml.safe_load(result.stdout)


def test_typed_options_override_the_file_and_untyped_defaults_do_not(tmp_path):
    config = _write(tmp_path, {"history": 4, "episode_seconds": 2, "payload": {"preset": "long"},
                               "terrain": {"kind": "rough"},
                               "profile": {"name": "sequential-steps"}, "seed": 9})
    out = tmp_path / "ds"
    untyped = _printed("collect", "--config", config, "--out", out)
    env = untyped["env"]
    assert (env["history"], env["episode_seconds"], env["payload"]["preset"],
            env["terrain"]["kind"], env["profile"]["name"]) == \
        (4, 2.0, "long", "rough", "sequential-steps")
    assert untyped["seed"] == env["seed"] == 9
    assert env["payload"]["mass_kg"] == 4.0 and env["mass_range_kg"] == [0.0, 10.0]
    typed = _printed("collect", "--config", config, "--out", out, "--history", "8",
                     "--payload", "short", "--terrain", "flat", "--seed", "2", "--mass", "3")
    env = typed["env"]
    assert (env["history"], env["payload"]["preset"], env["terrain"]["kind"]) == \
        (8, "short", "flat")
    assert env["episode_seconds"] == 2.0 and env["profile"]["name"] == "sequential-steps"
    assert typed["seed"] == env["seed"] == 2
    assert env["payload"]["mass_kg"] == 3.0 and env["mass_range_kg"] is None  # --mass fixes it
    # the same for eval and for the environment file a demo reads
    evaluated = _printed("eval", "--config", config, "--episodes", "2")
    assert evaluated["env"]["history"] == 4 and evaluated["episodes"] == 2
    demo = _printed("demo", "--config", config, "--history", "6")
    assert demo["history"] == 6 and demo["episode_seconds"] == 2.0 and demo["num_envs"] == 4


def test_a_file_that_fixes_the_mass_is_not_overridden_by_the_default_range(tmp_path):
    config = _write(tmp_path, {"payload": {"mass_kg": 6.0}})
    env = _printed("collect", "--config", config, "--out", tmp_path / "ds")["env"]
    assert env["payload"]["mass_kg"] == 6.0 and env["mass_range_kg"] is None
    ranged = _write(tmp_path, {"payload": {"mass_kg": 6.0}, "mass_range_kg": [1, 2]}, "r.yaml")
    env = _printed("collect", "--config", ranged, "--out", tmp_path / "ds")["env"]
    assert env["mass_range_kg"] == [1.0, 2.0]


def test_a_payload_preset_chosen_later_keeps_its_own_sizes():
    config = from_dict(EnvConfig, merge(dump_config(EnvConfig()),
                                        nest({"payload.preset": "long"})))
    assert config.payload.size_m == (1.6, 0.35, 0.06)
    assert from_dict(EnvConfig, {"payload": {"preset": "short", "length_m": 0.8}}) == EnvConfig()


@pytest.mark.parametrize("data, message", [
    ({"payload": {"colour": "red"}}, "unknown config key 'env.payload.colour'"),
    ({"rewards": {"force_tracking": "high"}},
     "env.rewards.force_tracking: expected a number, got 'high'"),
    ({"history": 4, "env": {"history": 4}}, "config key 'history' is given twice"),
    ({"leader": {"kind": "dancer"}}, "leader"),
    ({"episodes": "many"}, "episodes: expected an integer"),
])
def test_bad_config_files_name_the_field_and_write_nothing(tmp_path, data, message):
    config = _write(tmp_path, data)
    out = tmp_path / "ds"
    result = paint_data_cli("collect", "--config", config, "--out", out)
    assert result.returncode == 2, result.stderr
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_first_difference_names_the_dotted_field():
    old = dump_config(EnvConfig())
    new = dump_config(replace(EnvConfig(), payload=replace(EnvConfig().payload, mass_kg=5.0)))
    assert first_difference(old, new) == "payload.mass_kg"
    assert first_difference({"seed": 1, "env": {"seed": 1}}, {"seed": 2, "env": {"seed": 2}}) \
        == "seed"
    assert first_difference(old, old) is None


def test_resume_names_the_first_differing_field(tmp_path):
    out = tmp_path / "ds"
    args = ("collect", "--out", out, "--episodes", "1", "--episode-seconds", "0.2",
            "--formats", "lerobot")
    assert paint_data_cli(*args).returncode == 0
    result = paint_data_cli(*args[:4], "2", *args[5:], "--resume", "--payload", "long")
    assert result.returncode == 2
    assert "env.payload.preset differs (dataset: 'short', this run: 'long')" in result.stderr
    config = out / "meta" / "config.yaml"
    result = paint_data_cli("collect", "--config", config, "--out", out, "--episodes", "2",
                            "--resume", "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["episodes"] == 2
    frames = json.loads((out / "meta" / "info.json").read_text())["total_frames"]
    assert frames == 20 and np.isfinite(frames)


def test_print_config_writes_nothing(tmp_path):
    out = tmp_path / "never"
    result = paint_data_cli("collect", "--out", out, "--print-config")
    assert result.returncode == 0 and not out.exists()
    assert yaml.safe_load(result.stdout)["out"] == str(out)


def test_the_cli_reads_the_files_written_by_older_sessions(tmp_path):
    """A pure environment file (the form --config always took) still works for eval."""
    config = _write(tmp_path, {"terrain": {"kind": "rough", "rough_amplitude_m": 0.03}})
    printed = _printed("eval", "--config", config)
    assert printed["env"]["terrain"] == {**dump_config(EnvConfig().terrain), "kind": "rough",
                                         "rough_amplitude_m": 0.03}
