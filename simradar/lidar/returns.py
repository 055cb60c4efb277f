"""What comes back from a surface hit: detection (range gate and reflectivity), range noise and intensity."""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from simradar.lidar.config import LidarConfig
from simradar.world import Boxes

_SCENERY_REFLECTIVITY = {"static.guardrail": "guardrail_reflectivity", "static.barrier": "guardrail_reflectivity",
                         "static.post": "post_reflectivity", "static.pole": "post_reflectivity",
                         "static.sign": "sign_reflectivity", "static.building": "building_reflectivity"}


def box_reflectivity(boxes: Boxes, lidar: LidarConfig) -> np.ndarray:
    """(N,) reflectivity of each box from its category (vehicles share one, scenery by kind)."""
    return _reflectivity_of(boxes.category, lidar)


@lru_cache(maxsize=64)
def is_vehicle(categories: tuple[str, ...]) -> np.ndarray:
    """(N,) bool: a vehicle category (cached like the reflectivities)."""
    out = np.array([c.startswith("vehicle.") for c in categories], dtype=bool)
    out.setflags(write=False)
    return out


@lru_cache(maxsize=64)
def _reflectivity_of(categories: tuple[str, ...], lidar: LidarConfig) -> np.ndarray:
    """Cached: the scenery of a scene is the same in every snapshot."""
    out = np.array([lidar.vehicle_reflectivity if c.startswith("vehicle.")
                    else getattr(lidar, _SCENERY_REFLECTIVITY.get(c, "post_reflectivity")) for c in categories])
    out.setflags(write=False)
    return out


def detected(range_m: np.ndarray, reflectivity: np.ndarray, cos_incidence: np.ndarray, lidar: LidarConfig) -> np.ndarray:
    """Inside the range gate and bright enough: range <= usable_range * sqrt(rho cos^k / rho_ref) (echo ~ rho cos^k
    / R^2)."""
    reach_m = lidar.usable_range_m * np.sqrt(reflectivity * cos_incidence ** lidar.incidence_exponent
                                             / lidar.reference_reflectivity)
    return (range_m >= lidar.min_range_m) & (range_m <= np.minimum(reach_m, lidar.max_range_m))


def intensity(reflectivity: np.ndarray, cos_incidence: np.ndarray, lidar: LidarConfig,
              speckle_normal: np.ndarray) -> np.ndarray:
    """Integer intensity 0..255 (float32, as nuScenes): intensity_scale rho cos(incidence)^k, times a log-normal
    speckle of `intensity_speckle_db` per unit of the standard normal draws `speckle_normal`."""
    speckle = 10.0 ** (lidar.intensity_speckle_db * speckle_normal / 10.0)
    echo = lidar.intensity_scale * reflectivity * cos_incidence ** lidar.incidence_exponent * speckle
    return np.clip(np.round(echo), 0, 255).astype(np.float32)


def box_muller(u1: np.ndarray, u2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two independent standard normal arrays from two uniform [0, 1) arrays (Box-Muller; uniforms are 6x
    cheaper to draw than normals, and the compiled path turns only the returning rays' into normals)."""
    radius = np.sqrt(-2.0 * np.log1p(-u1))  # 1 - u1 in (0, 1]
    angle = 2.0 * np.pi * u2
    return radius * np.cos(angle), radius * np.sin(angle)
