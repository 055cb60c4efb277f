"""Export parameters: how a generated run is laid out as a nuScenes dataset (see docs/DATA_LAYOUT.md)."""
from __future__ import annotations

import re
from typing import Literal

import pydantic

from typedyaml import StrictModel


class ExportConfig(StrictModel):
    """The nuScenes export: version string, keyframes, which camera frames to write, names and truth tolerances."""

    version: str = "v1.0-sim"
    keyframe_rate_hz: float = pydantic.Field(2.0, gt=0)
    # 'all': every camera frame (keyframes under samples/, the rest under sweeps/);
    # 'keyframes_and_previous': only keyframes and the `frames_before_keyframe` frames before each.
    camera_frames: Literal["all", "keyframes_and_previous"] = "all"
    frames_before_keyframe: int = pydantic.Field(2, ge=0)
    # Lidar sweeps, the same choice: 'all' (20 Hz, as nuScenes) or only each keyframe sweep and the
    # `lidar_sweeps_before_keyframe` sweeps before it (those are then the only ones simulated).
    lidar_sweeps: Literal["all", "keyframes_and_previous"] = "all"
    lidar_sweeps_before_keyframe: int = pydantic.Field(0, ge=0)
    jpeg_quality: int = pydantic.Field(90, ge=1, le=100)
    # Vehicles whose box centre lies within this horizontal distance of the ego get a sample_annotation.
    annotation_range_m: float = pydantic.Field(150.0, gt=0)
    # A true radar point counts as visible if its camera depth <= depth map + abs + rel * depth.
    visibility_tolerance_m: float = pydantic.Field(0.25, ge=0)
    visibility_tolerance_rel: float = pydantic.Field(0.01, ge=0)
    # A body moving faster than this in the world is 'moving' (truth and the vehicle.moving attribute).
    moving_speed_threshold_mps: float = pydantic.Field(0.2, ge=0)
    log_name_prefix: str = "simradar"
    location: str = "simradar-highway"
    vehicle_name: str = "sim-ego"
    date_captured: str = "2024-01-01"
    start_timestamp_us: int = pydantic.Field(1_700_000_000_000_000, ge=0)  # first scene's start time
    scene_gap_s: float = pydantic.Field(10.0, ge=0)  # time between the end of one scene and the start of the next
    map_size_px: int = pydantic.Field(64, gt=0)  # side of the square placeholder map mask
    map_category: str = "semantic_prior"

    @pydantic.field_validator("version", "log_name_prefix", "location", "vehicle_name")
    @classmethod
    def _file_name_safe(cls, value: str) -> str:
        if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._+-]*", value):
            raise ValueError("must be a non-empty name of letters, digits, '.', '_', '+', '-'")
        return value

    @pydantic.field_validator("date_captured")
    @classmethod
    def _iso_date(cls, value: str) -> str:
        if not re.fullmatch(r"\d{4}-\d{2}-\d{2}", value):
            raise ValueError("must be a date YYYY-MM-DD")
        return value
