"""Camera rig parameters (nuScenes CAM_FRONT, n015 calibration, by default)."""
from __future__ import annotations

import numpy as np
import pydantic

from simradar.geometry import BODY_FROM_OPTICAL, RigidTransform, intrinsic_matrix, rotation_ypr
from typedyaml import StrictModel


class RenderConfig(StrictModel):
    """Look of the rendered frames: haze, lighting, colour randomisation and sensor noise."""

    near_plane_m: float = pydantic.Field(0.1, gt=0)  # faces are clipped to camera-frame z > near_plane_m
    haze_distance_m: float = pydantic.Field(700.0, gt=0)  # e-folding distance of the blend towards the horizon colour
    marking_range_m: float = pydantic.Field(200.0, gt=0)  # lane markings farther from the camera are not drawn
    sun_azimuth_deg: float = 35.0  # direction the sunlight comes from, counter-clockwise from global +x
    sun_elevation_deg: float = pydantic.Field(50.0, gt=0, le=90)
    sun_jitter_deg: float = pydantic.Field(2.0, ge=0)  # per-frame std of the sun direction
    ambient: float = pydantic.Field(0.45, ge=0, le=1)  # share of light that does not depend on the face normal
    exposure_jitter: float = pydantic.Field(0.04, ge=0, lt=0.5)  # per-frame relative std of the overall brightness
    colour_jitter: float = pydantic.Field(0.04, ge=0, lt=0.5)  # per-frame relative std of each box's paint RGB
    noise_sigma_dn: float = pydantic.Field(2.5, ge=0, le=20)  # std of the additive sensor noise, 8-bit digital numbers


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
    render: RenderConfig = RenderConfig()

    @property
    def intrinsic(self) -> np.ndarray:
        """(3, 3) camera matrix K in pixels."""
        return intrinsic_matrix(self.fx_px, self.fy_px, self.cx_px, self.cy_px)

    @property
    def extrinsic(self) -> RigidTransform:
        """camera (optical frame) -> ego."""
        yaw, pitch, roll = np.radians(self.rotation_ego_ypr_deg)
        return RigidTransform(rotation_ypr(yaw, pitch, roll) @ BODY_FROM_OPTICAL, np.asarray(self.translation_ego_m, float))
