"""The simulator's typed configuration: one `SimConfig` per run, loaded and validated here only.

A sim YAML names its sensor rig with `rig_file` (a path relative to the YAML file); keys under `rig:` in the
sim YAML override the rig file's. Every unknown or mistyped key is a `ConfigError` naming file, key and choices.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import pydantic

from simradar.camera.config import CameraConfig
from simradar.export.config import ExportConfig
from simradar.radar.config import RadarConfig
from simradar.traffic.config import TrafficConfig
from typedyaml import ConfigError, StrictModel, apply_overrides, load_yaml, validate

DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "configs" / "sim" / "highway.yaml"


class RigConfig(StrictModel):
    """The sensors on the ego."""

    camera: CameraConfig = CameraConfig()
    radar: RadarConfig = RadarConfig()


class SimConfig(StrictModel):
    """A whole generation run: traffic, sensors, export and the seed."""

    seed: int = 0
    scenes: int = pydantic.Field(2, gt=0)
    scene_seconds: float = pydantic.Field(20.0, gt=0)
    traffic: TrafficConfig = TrafficConfig()
    rig: RigConfig = RigConfig()
    export: ExportConfig = ExportConfig()


def _deep_merge(base: dict[str, Any], top: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in top.items():
        out[key] = _deep_merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def load_rig_config(path: str | Path) -> RigConfig:
    """Load a rig YAML (keys `camera`, `radar`)."""
    return validate(RigConfig, load_yaml(path), str(path))


def load_sim_config(path: str | Path = DEFAULT_CONFIG, overrides: list[str] | None = None) -> SimConfig:
    """Load a sim YAML, its rig file and `key.path=value` overrides into a validated SimConfig."""
    path = Path(path)
    data = load_yaml(path)
    rig_file = data.pop("rig_file", None)
    if rig_file is not None:
        if not isinstance(rig_file, str):
            raise ConfigError(f"{path}: 'rig_file' must be a path string, got {rig_file!r}")
        rig_path = (path.parent / rig_file).resolve()
        rig_data = load_yaml(rig_path)
        if not isinstance(rig_data, dict):
            raise ConfigError(f"{rig_path}: expected a mapping with keys camera, radar")
        data["rig"] = _deep_merge(rig_data, data.get("rig") or {})
    data = apply_overrides(data, overrides or [], str(path))
    return validate(SimConfig, data, str(path))
