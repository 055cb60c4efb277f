"""Lidar rig parameters (nuScenes LIDAR_TOP, a Velodyne HDL-32E, n015 calibration, by default).

Sensor frame (as nuScenes): x, y horizontal, z up along the spin axis; the nuScenes mount turns it by -90 deg in
yaw, so sensor +y points forward and +x to the right of the ego. Every number lives here with its unit.
"""
from __future__ import annotations

import numpy as np
import pydantic

from simradar.geometry import RigidTransform, rotation_from_quaternion
from typedyaml import StrictModel

def Reflectivity(default: float):  # noqa: N802 (a field factory, read like a type)
    return pydantic.Field(default, ge=0.0, le=1.0)


class LidarConfig(StrictModel):
    """A rotating multi-beam lidar on the ego; `enabled: false` writes nothing lidar at all."""

    enabled: bool = False
    channel: str = "LIDAR_TOP"
    # Mount (sensor -> ego), the real n015 calibrated_sensor record of LIDAR_TOP.
    translation_ego_m: tuple[float, float, float] = (0.943713, 0.0, 1.84023)
    rotation_ego_wxyz: tuple[float, float, float, float] = (
        0.7077955119163518, -0.006492242056004365, 0.010646214713995808, -0.7063073142877817)
    rate_hz: float = pydantic.Field(20.0, gt=0)  # revolutions per second; one sweep per revolution
    phase_s: float = pydantic.Field(0.05, ge=0)  # first sweep timestamp (its end) after the scene start

    # Beams: evenly spaced elevations, ring 0 the lowest (HDL-32E: 32 beams, +10.67 to -30.67 deg, 1.33 deg apart).
    beams: int = pydantic.Field(32, ge=1)
    elevation_min_deg: float = pydantic.Field(-30.67, gt=-90, lt=90)
    elevation_max_deg: float = pydantic.Field(10.67, gt=-90, lt=90)
    # Firing cycle of all beams (HDL-32E: 46.08 us, so 1,085 firings in a 50 ms revolution).
    firing_period_us: float = pydantic.Field(46.08, gt=0)
    # Relative std of the motor speed per sweep; v1.0-mini keyframes hold 1,075-1,088 firings, std ~0.9 of 1,085.
    rotation_jitter_rel: float = pydantic.Field(0.0008, ge=0, lt=0.05)
    # Sensor-frame azimuth of the first firing (counter-clockwise from sensor +x); the head turns clockwise.
    # 180 deg: the real scene-0061 sweep starts looking to the ego's left and passes the front a quarter turn later.
    start_azimuth_deg: float = pydantic.Field(180.0, ge=-360, le=360)

    # Returns: a surface is detected up to usable_range_m * sqrt(reflectivity * cos(incidence) / reference).
    min_range_m: float = pydantic.Field(0.3, ge=0)
    max_range_m: float = pydantic.Field(100.0, gt=0)  # hard limit of the range gate
    usable_range_m: float = pydantic.Field(70.0, gt=0)  # range of a head-on surface of reference_reflectivity
    reference_reflectivity: float = pydantic.Field(0.1, gt=0, le=1)
    # Echo strength ~ reflectivity * cos(incidence)^k / R^2; k < 1 (not Lambertian's 1) keeps the ground at grazing
    # incidence in view as far as in the real scene-0061 sweep (ground returns of the -2.7 deg ring at ~39 m).
    incidence_exponent: float = pydantic.Field(0.3, ge=0)
    range_noise_m: float = pydantic.Field(0.02, ge=0)  # 1 sigma, Gaussian (HDL-32E: < 2 cm accuracy)

    # Reflectivity per surface; intensity = intensity_scale * reflectivity * cos(incidence)^k * speckle (dB-uniform),
    # clipped to 0..255 (HDL-32E calibrated reflectivity: 0-100 for diffuse surfaces of 0-100 %; the real
    # scene-0061 sweep: median 12, mean 19 beyond 1 m).
    intensity_scale: float = pydantic.Field(100.0, gt=0)
    ground_reflectivity: float = Reflectivity(0.1)  # asphalt
    vehicle_reflectivity: float = Reflectivity(0.15)  # car paint
    guardrail_reflectivity: float = Reflectivity(0.2)  # galvanised steel
    post_reflectivity: float = Reflectivity(0.2)
    sign_reflectivity: float = Reflectivity(0.9)  # retro-reflective sheeting
    building_reflectivity: float = Reflectivity(0.15)  # concrete and glass facades
    # The ego's own roof, as a box in the ego frame: the lowest beams hit it (in the real sweep rings 0-3, at
    # 0.5-0.9 m). Its points are kept, as in nuScenes (kind KIND_EGO in truth).
    ego_roof_center_ego_m: tuple[float, float, float] = (0.94, 0.0, 0.76)
    ego_roof_size_wlh_m: tuple[float, float, float] = (1.3, 1.3, 1.52)
    intensity_speckle_db: float = pydantic.Field(2.0, ge=0)  # std of the per-point fluctuation (uniform in dB)

    @pydantic.model_validator(mode="after")
    def _cross_checks(self) -> "LidarConfig":
        if self.elevation_min_deg >= self.elevation_max_deg and self.beams > 1:
            raise ValueError(f"elevation_min_deg {self.elevation_min_deg} must be below elevation_max_deg "
                             f"{self.elevation_max_deg}")
        if self.min_range_m >= self.max_range_m:
            raise ValueError(f"min_range_m {self.min_range_m} must be below max_range_m {self.max_range_m}")
        if self.firing_period_us * 2 > 1e6 / self.rate_hz:
            raise ValueError(f"firing_period_us {self.firing_period_us} leaves fewer than 2 firings per revolution")
        if not np.isclose(np.linalg.norm(self.rotation_ego_wxyz), 1.0, atol=1e-6):
            raise ValueError(f"rotation_ego_wxyz must be a unit quaternion, got {self.rotation_ego_wxyz}")
        return self

    @property
    def extrinsic(self) -> RigidTransform:
        """lidar -> ego."""
        return RigidTransform(rotation_from_quaternion(np.asarray(self.rotation_ego_wxyz)),
                              np.asarray(self.translation_ego_m, float))

    @property
    def sweep_period_us(self) -> float:
        return 1e6 / self.rate_hz

    @property
    def nominal_firings(self) -> float:
        """Firings per revolution at the nominal motor speed (not rounded)."""
        return self.sweep_period_us / self.firing_period_us
