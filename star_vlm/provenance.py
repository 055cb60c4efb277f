"""The provenance header every star_vlm output carries: schema and package version, dataroot, version, config.

One function so that the bench summary, the audit, compare, stress and TAD outputs cannot drift apart.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import pydantic

import star_vlm


def provenance(dataroot: str | Path | None, version: str | None, config: Any) -> dict[str, Any]:
    """{"schema_version", "star_vlm_version", "dataroot", "version", "config"}; `config` a pydantic model (dumped as
    JSON values) or an already plain mapping; dataroot / version None where the output has none (e.g. compare)."""
    if isinstance(config, pydantic.BaseModel):
        config = config.model_dump(mode="json")
    header: dict[str, Any] = {"schema_version": star_vlm.SCHEMA_VERSION, "star_vlm_version": star_vlm.__version__}
    if dataroot is not None:
        header["dataroot"] = str(dataroot)
    if version is not None:
        header["version"] = version
    header["config"] = config
    return header
