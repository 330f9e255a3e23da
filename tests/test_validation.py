"""The checks of paint_data.validation, and the library entry points that run them: from
Python, a bad value is a ConfigError naming it, raised before any simulation or file write."""

import math
import os
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from paint_data.errors import ConfigError
from paint_data.task import CONTROL_DT_S
from paint_data.validation import (
    MAX_EPISODE_S,
    MAX_MASS_KG,
    check_count,
    check_duration,
    check_mass,
    check_output_dir,
    check_output_file,
    parse_masses,
)

ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)
ESTIMATOR = Path(__file__).resolve().parents[1] / "artifacts" / "estimator" / "estimator.onnx"


@given(ANY_FLOAT)
def test_a_duration_is_finite_and_at_least_one_control_step(seconds):
    if math.isfinite(seconds) and CONTROL_DT_S <= seconds <= MAX_EPISODE_S:
        assert check_duration(seconds, "--episode-seconds") == seconds
    else:
        with pytest.raises(ConfigError, match="--episode-seconds must be a finite duration"):
            check_duration(seconds, "--episode-seconds")


@given(st.one_of(st.integers(), ANY_FLOAT, st.booleans(), st.text(max_size=3)))
def test_a_count_is_a_whole_number_in_range(value):
    whole = isinstance(value, int) and not isinstance(value, bool)
    if whole and 1 <= value <= 100:
        assert check_count(value, "--episodes", 1, 100) == value
    else:
        with pytest.raises(ConfigError, match="--episodes must be a whole number from 1 to 100"):
            check_count(value, "--episodes", 1, 100)


@given(st.lists(ANY_FLOAT, min_size=1, max_size=4))
def test_a_mass_list_holds_only_finite_masses_in_range(masses):
    text = ",".join(repr(m) for m in masses)
    if all(math.isfinite(m) and 0 <= m <= MAX_MASS_KG for m in masses):
        assert parse_masses(text, "--masses") == masses
    else:
        with pytest.raises(ConfigError, match="--masses"):
            parse_masses(text, "--masses")
    for mass in masses:
        if not (math.isfinite(mass) and 0 <= mass <= MAX_MASS_KG):
            with pytest.raises(ConfigError, match="--mass must be a finite mass"):
                check_mass(mass, "--mass")


def _tree(root):
    return sorted(os.path.relpath(os.path.join(d, n), root)
                  for d, dirs, files in os.walk(root) for n in dirs + files)


def test_output_paths_are_refused_as_files_inside_files_and_datasets_without_writing(tmp_path):
    (tmp_path / "file").write_text("x")
    (tmp_path / "ds" / "meta").mkdir(parents=True)
    (tmp_path / "ds" / "meta" / "info.json").write_text("{}")
    before = _tree(tmp_path)
    assert check_output_dir(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert check_output_dir(tmp_path / "ds", dataset=True) == tmp_path / "ds"
    for path, message in [(tmp_path / "file", "is a file, not a directory"),
                          (tmp_path / "file" / "x" / "y", "lies inside the file"),
                          (tmp_path / "ds", "holds a dataset"), ("", "is empty")]:
        with pytest.raises(ConfigError, match=message):
            check_output_dir(path, "--out")
    with pytest.raises(ConfigError, match="is a directory, not a file"):
        check_output_file(tmp_path, "--out")
    with pytest.raises(ConfigError, match="lies inside the file"):
        check_output_file(tmp_path / "file" / "x.json", "--out")
    assert _tree(tmp_path) == before


@pytest.fixture
def no_simulation(monkeypatch):
    from paint_data.sim.env import TransportEnv

    def refuse(self, *args, **kwargs):
        raise AssertionError("a simulation started before the bad value was refused")

    monkeypatch.setattr(TransportEnv, "__init__", refuse)


@pytest.mark.parametrize("seconds", [math.nan, math.inf, -1.0, 0.0, 0.01, 1e9])
def test_env_config_refuses_episodes_shorter_than_a_step_or_not_finite(seconds):
    from paint_data.sim.env import EnvConfig

    with pytest.raises(ConfigError, match="episode_seconds must be a finite duration"):
        EnvConfig(episode_seconds=seconds)


@pytest.mark.parametrize("mass", [math.nan, math.inf, -math.inf, -0.5, 1e6])
def test_payload_and_mass_range_refuse_non_finite_masses(mass):
    from paint_data.sim.env import EnvConfig
    from paint_data.sim.scene import PayloadConfig

    with pytest.raises(ConfigError, match="payload mass"):
        PayloadConfig(mass_kg=mass)
    with pytest.raises(ConfigError, match="mass range"):
        EnvConfig(mass_range_kg=(0.0, mass))


def test_library_entry_points_refuse_bad_values_before_simulating(no_simulation, tmp_path):
    from paint_data.collect.run import CollectConfig
    from paint_data.eval.evaluate import evaluate
    from paint_data.models.teacher_config import TeacherConfig
    from paint_data.sim.env import EnvConfig
    from paint_data.sim.envelope import measure_envelope

    file = tmp_path / "file"
    file.write_text("x")
    cases = [
        (lambda: evaluate("admittance", EnvConfig(), masses=[math.inf]), "--masses"),
        (lambda: evaluate("admittance", EnvConfig(), masses=[2.0], out=file), "is a file"),
        (lambda: evaluate("admittance", EnvConfig(), episodes=0), "--episodes"),
        (lambda: measure_envelope([math.nan]), "masses_kg"),
        (lambda: measure_envelope([0.0], seconds=0.01), "seconds"),
        (lambda: CollectConfig(out=str(file)), "is a file"),
        (lambda: CollectConfig(out=str(file / "ds")), "lies inside the file"),
        (lambda: CollectConfig(out=str(tmp_path / "d"), seed=-1), "--seed"),
        (lambda: TeacherConfig(out=str(file)), "is a file"),
        (lambda: TeacherConfig(out=str(tmp_path / "t"), episode_seconds=math.nan),
         "episode_seconds"),
        (lambda: TeacherConfig(out=str(tmp_path / "t"), mass_range_kg=(5.0, 1.0)),
         "mass_range_kg"),
        (lambda: TeacherConfig(out=str(tmp_path / "t"), intent_force_max_n=-1.0),
         "intent_force_max_n"),
        (lambda: TeacherConfig(out=str(tmp_path / "t"), force_tracking_sigma=0.0),
         "force_tracking_sigma"),
    ]
    for call, needle in cases:
        with pytest.raises(ConfigError, match=needle):
            call()
    assert _tree(tmp_path) == ["file"]


def test_training_configs_refuse_missing_datasets_and_bad_outputs(dataset, tmp_path):
    from paint_data.models.student_config import StudentConfig
    from paint_data.models.train_estimator import EstimatorTrainConfig

    (tmp_path / "file").write_text("x")
    file = str(tmp_path / "file")
    with pytest.raises(ConfigError, match="--dataset .* is not a dataset"):
        EstimatorTrainConfig(dataset=str(tmp_path), out=str(tmp_path / "e"))
    with pytest.raises(ConfigError, match="--out .* is a file"):
        EstimatorTrainConfig(dataset=str(dataset), out=file)
    with pytest.raises(ConfigError, match="--link-mass-scale"):
        EstimatorTrainConfig(dataset=str(dataset), out=str(tmp_path / "e"),
                             link_mass_scale=math.nan)
    with pytest.raises(ConfigError, match="--out .* lies inside the file"):
        StudentConfig(dataset=str(dataset), out=file + "/s")
    with pytest.raises(ConfigError, match="--dataset .* does not exist"):
        StudentConfig(dataset=str(tmp_path / "none"), out=str(tmp_path / "s"))
    assert _tree(tmp_path) == ["file"]


def test_saliency_refuses_a_run_shorter_than_its_schedule(no_simulation):
    from paint_data.eval.saliency import saliency_run
    from paint_data.formats.estimator_file import load_estimator

    with pytest.raises(ConfigError, match="--episode-seconds must be a finite duration from 3"):
        saliency_run(load_estimator(ESTIMATOR), episode_seconds=1.0)
