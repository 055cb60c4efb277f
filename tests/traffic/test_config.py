"""Sim configs load; bad traffic keys and values are ConfigErrors that name them."""
from pathlib import Path

import pytest

from simradar.config import load_sim_config
from simradar.traffic.config import TrafficConfig
from typedyaml import ConfigError, load_yaml, validate

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "sim"
RIG = CONFIGS.parent / "rig" / "nuscenes.yaml"


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.yaml")), ids=lambda p: p.name)
def test_every_sim_config_loads(path):
    if RIG.is_file():
        cfg = load_sim_config(path)
        traffic = cfg.traffic
    else:
        traffic = validate(TrafficConfig, load_yaml(path)["traffic"], str(path))
    assert isinstance(traffic, TrafficConfig)


def _write(tmp_path, text: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


def test_unknown_traffic_key_is_named(tmp_path):
    path = _write(tmp_path, "traffic:\n  lanes_cout: 3\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml.*traffic\.lanes_cout.*lanes_count"):
        load_sim_config(path)


@pytest.mark.parametrize("key,value", [("vehicles_count", -1), ("parked_count", -2), ("simulation_frequency_hz", 0),
                                       ("stopped_count", -1)])
def test_impossible_values_are_named(tmp_path, key, value):
    path = _write(tmp_path, f"traffic:\n  {key}: {value}\n")
    with pytest.raises(ConfigError, match=rf"traffic\.{key}"):
        load_sim_config(path)


def test_unknown_scenario_and_bad_ranges(tmp_path):
    with pytest.raises(ConfigError, match="traffic.scenario"):
        load_sim_config(_write(tmp_path, "traffic:\n  scenario: racetrack\n"))
    with pytest.raises(ConfigError, match="min > max"):
        load_sim_config(_write(tmp_path, "traffic:\n  parked_ahead_m: [300, 20]\n"))
    with pytest.raises(ConfigError, match="ego.lane"):
        load_sim_config(_write(tmp_path, "traffic:\n  lanes_count: 2\n  ego:\n    lane: 5\n"))
