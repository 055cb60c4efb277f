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
from simradar.lidar.config import LidarConfig
from simradar.radar.config import RadarConfig
from simradar.traffic.config import TrafficConfig
from typedyaml import ConfigError, StrictModel, apply_overrides, load_yaml, validate

DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "configs" / "sim" / "highway.yaml"


class RigConfig(StrictModel):
    """The sensors on the ego."""

    camera: CameraConfig = CameraConfig()
    radar: RadarConfig = RadarConfig()
    lidar: LidarConfig = LidarConfig()

    @pydantic.model_serializer(mode="wrap")
    def _without_disabled_lidar(self, handler: Any) -> dict[str, Any]:
        """A disabled lidar is left out of dumps (the manifest), so a run without it records what it recorded
        before the lidar existed, byte for byte."""
        data = handler(self)
        if isinstance(data, dict) and not self.lidar.enabled:
            data.pop("lidar", None)
        return data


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
    """Load a rig YAML (keys `camera`, `radar`, `lidar`)."""
    return validate(RigConfig, load_yaml(path), str(path))


def load_sim_config(path: str | Path = DEFAULT_CONFIG, overrides: list[str] | None = None) -> SimConfig:
    """Load a sim YAML, its rig file and `key.path=value` overrides into a validated SimConfig.

    Every fault is reported against the file that holds it, in one message: the rig file's keys are
    checked against the rig file on their own, the sim YAML's against the sim YAML, and a rig file that cannot be
    used (missing: a sim YAML copied away from its rig; or faulty) is reported beside the sim YAML's own faults
    (checked with rig defaults) rather than hiding them."""
    path = Path(path)
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    rig_file = data.pop("rig_file", None)
    if rig_file is not None:
        faults: list[str] = []
        rig_data = _rig_file_data(path, rig_file, faults)
        if rig_data is None:  # the sim YAML's own faults too (checked with rig defaults), so none hides another
            try:
                validate(SimConfig, apply_overrides(data, overrides or [], str(path)), str(path))
            except ConfigError as exc:
                faults.append(str(exc))
            raise ConfigError("; also ".join(faults))
        data["rig"] = _deep_merge(rig_data, data.get("rig") or {})
    data = apply_overrides(data, overrides or [], str(path))
    config = validate(SimConfig, data, str(path))
    keyframe_interval_s = 1.0 / config.export.keyframe_rate_hz
    if config.scene_seconds < keyframe_interval_s:
        raise ConfigError(f"{path}: 'scene_seconds' = {config.scene_seconds:g} s is shorter than one keyframe "
                          f"interval (1 / export.keyframe_rate_hz = {keyframe_interval_s:g} s): the scene would have "
                          "no usable keyframe")
    return config


def _rig_file_data(path: Path, rig_file: Any, faults: list[str]) -> dict[str, Any] | None:
    """The rig file named by `rig_file` in sim YAML `path`, checked on its own; None (and a fault) if unusable."""
    if not isinstance(rig_file, str):
        faults.append(f"{path}: 'rig_file' must be a path string, got {rig_file!r}")
        return None
    rig_path = (path.parent / rig_file).resolve()
    if not rig_path.is_file():
        faults.append(f"{path}: 'rig_file' {rig_file!r} not found (looked for {rig_path}, relative to the sim "
                      "YAML's folder)")
        return None
    try:
        rig_data = load_yaml(rig_path)
        validate(RigConfig, rig_data, str(rig_path))
    except ConfigError as exc:
        faults.append(str(exc).replace("expected a mapping at the top level", "expected a mapping with keys camera, "
                                       "radar"))
        return None
    return rig_data
