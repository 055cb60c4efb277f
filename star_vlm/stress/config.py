"""A stress sweep's typed configuration (configs/stress/*.yaml), validated here only."""
from __future__ import annotations

from pathlib import Path

import pydantic

from star_vlm.config import DEFAULT_CONFIG as DEFAULT_BENCH_CONFIG
from star_vlm.stress.parameters import SweepParameter, sweep_parameter
from typedyaml import ConfigError, StrictModel, apply_overrides, load_yaml, validate


class StressConfig(StrictModel):
    """One parameter swept over `values`; scenes from `sim_config` (paths relative to the stress YAML)."""

    parameter: str
    values: tuple[float, ...] = pydantic.Field(min_length=1)
    sim_config: str = "../sim/highway.yaml"
    bench_config: str = str(DEFAULT_BENCH_CONFIG)
    scenes: int = pydantic.Field(2, ge=1)
    scene_seconds: float = pydantic.Field(6.0, gt=0)
    seed: int = 0
    workers: int = pydantic.Field(2, ge=1, le=32)
    model: str | None = None  # optional checkpoint dir: its metrics are measured at every point too
    model_split: str = "all"  # which QA split the model is scored on

    @pydantic.field_validator("values")
    @classmethod
    def _distinct(cls, values: tuple[float, ...]) -> tuple[float, ...]:
        if len(set(values)) != len(values):
            raise ValueError(f"sweep values must be distinct, got {list(values)}")
        return values


def load_stress_config(path: str | Path, overrides: list[str] | None = None) -> tuple[StressConfig, SweepParameter]:
    """Load and check a stress YAML; paths inside are resolved against its folder."""
    path = Path(path)
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    data = apply_overrides(data, list(overrides or []), f"{path} (--set)")
    cfg = validate(StressConfig, data, str(path))
    parameter = sweep_parameter(cfg.parameter, f"{path}: field 'parameter'")
    resolved = {}
    for key in ("sim_config", "bench_config", "model"):
        value = getattr(cfg, key)
        if value is not None:
            full = (path.parent / value).resolve()
            if not full.exists():
                raise ConfigError(f"{path}: field '{key}': {full} not found")
            resolved[key] = str(full)
    return cfg.model_copy(update=resolved), parameter
