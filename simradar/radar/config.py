"""Radar rig parameters (nuScenes RADAR_FRONT, Continental ARS 408-21, by default)."""
from __future__ import annotations

import numpy as np
import pydantic

from simradar.geometry import RigidTransform, rotation_z
from typedyaml import StrictModel


class RadarConfig(StrictModel):
    """A 2D automotive radar on the ego. Frame: x forward (boresight), y left, z up; detections have z = 0."""

    channel: str = "RADAR_FRONT"
    translation_ego_m: tuple[float, float, float] = (3.412, 0.0, 0.5)
    yaw_deg: float = 0.2
    rate_hz: float = pydantic.Field(13.0, gt=0)
    phase_s: float = pydantic.Field(0.031, ge=0)  # first sweep time after the scene start, independent of the camera

    @property
    def extrinsic(self) -> RigidTransform:
        """radar -> ego."""
        return RigidTransform(rotation_z(np.radians(self.yaw_deg)), np.asarray(self.translation_ego_m, float))
