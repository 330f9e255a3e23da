import pytest

from paint_data.config import dump_config, from_dict, load_config
from paint_data.errors import ConfigError
from paint_data.sim.env import EnvConfig


def test_yaml_round_trip_builds_nested_dataclasses(tmp_path):
    config = EnvConfig(history=4, mass_range_kg=(1.0, 2.0))
    config.terrain.kind = "rough"
    path = tmp_path / "env.yaml"
    import yaml
    path.write_text(yaml.safe_dump(dump_config(config)))
    loaded = load_config(EnvConfig, path)
    assert loaded == config
    assert loaded.terrain.kind == "rough" and loaded.mass_range_kg == (1.0, 2.0)


def test_values_are_validated_where_they_live():
    with pytest.raises(ConfigError, match="unknown terrain 'ice'"):
        from_dict(EnvConfig, {"terrain": {"kind": "ice"}})
    with pytest.raises(ConfigError, match="unknown config key 'terrain.height'"):
        from_dict(EnvConfig, {"terrain": {"height": 1}})
    with pytest.raises(ConfigError, match="history: expected an integer, got 2.5"):
        from_dict(EnvConfig, {"history": 2.5})
    assert from_dict(EnvConfig, {"mass_range_kg": None}).mass_range_kg is None
