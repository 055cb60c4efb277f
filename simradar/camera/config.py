"""Camera rig parameters (nuScenes CAM_FRONT, n015 calibration, by default)."""
from __future__ import annotations

import numpy as np
import pydantic

from simradar.geometry import BODY_FROM_OPTICAL, RigidTransform, intrinsic_matrix, rotation_ypr
from typedyaml import StrictModel


class CameraConfig(StrictModel):
    """A pinhole camera on the ego. Frame: x right, y down, z forward (optical axis)."""

    channel: str = "CAM_FRONT"
    width_px: int = pydantic.Field(1600, gt=0)
    height_px: int = pydantic.Field(900, gt=0)
    fx_px: float = pydantic.Field(1266.417, gt=0)
    fy_px: float = pydantic.Field(1266.417, gt=0)
    cx_px: float = 816.267
    cy_px: float = 491.507
    translation_ego_m: tuple[float, float, float] = (1.70, 0.016, 1.51)
    # Orientation of the camera body (x forward, y left, z up) in the ego frame: yaw, pitch, roll in degrees.
    rotation_ego_ypr_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rate_hz: float = pydantic.Field(12.0, gt=0)
    phase_s: float = pydantic.Field(0.0, ge=0)  # first frame time after the scene start

    @property
    def intrinsic(self) -> np.ndarray:
        """(3, 3) camera matrix K in pixels."""
        return intrinsic_matrix(self.fx_px, self.fy_px, self.cx_px, self.cy_px)

    @property
    def extrinsic(self) -> RigidTransform:
        """camera (optical frame) -> ego."""
        yaw, pitch, roll = np.radians(self.rotation_ego_ypr_deg)
        return RigidTransform(rotation_ypr(yaw, pitch, roll) @ BODY_FROM_OPTICAL, np.asarray(self.translation_ego_m, float))
