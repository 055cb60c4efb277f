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


def detected(range_m: np.ndarray, reflectivity: np.ndarray, cos_incidence: np.ndarray,
             lidar: LidarConfig) -> np.ndarray:
    """Inside the range gate and bright enough: range <= usable_range * sqrt(rho cos^k / rho_ref) (echo ~ rho cos^k
    / R^2)."""
    reach_m = lidar.usable_range_m * np.sqrt(reflectivity * cos_incidence ** lidar.incidence_exponent
                                             / lidar.reference_reflectivity)
    return (range_m >= lidar.min_range_m) & (range_m <= np.minimum(reach_m, lidar.max_range_m))


SQRT3 = float(np.sqrt(3.0))  # a uniform variable on [-sqrt(3) s, sqrt(3) s] has std s


def intensity(reflectivity: np.ndarray, cos_incidence: np.ndarray, lidar: LidarConfig,
              speckle_uniform: np.ndarray) -> np.ndarray:
    """Integer intensity 0..255 (float32, as nuScenes): intensity_scale rho cos(incidence)^k, times a speckle
    uniform in dB with std `intensity_speckle_db`, from the uniform [0, 1) draws `speckle_uniform`."""
    speckle_db = lidar.intensity_speckle_db * SQRT3 * (2.0 * speckle_uniform - 1.0)
    speckle = 10.0 ** (speckle_db / 10.0)
    echo = lidar.intensity_scale * reflectivity * cos_incidence ** lidar.incidence_exponent * speckle
    return np.clip(np.round(echo), 0, 255).astype(np.float32)

