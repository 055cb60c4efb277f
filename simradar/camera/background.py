"""What is constant for one camera on flat ground: pixel coordinates, the ground's inverse depth, the shaded
background images (sky, off-road ground, asphalt, markings) and a sensor-noise tile. Computed once per CameraConfig
and machine (`constants_cache`: read back from disk by later processes)."""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from simradar.camera.config import CameraConfig
from simradar.camera.constants_cache import cached_arrays
from simradar.camera.pinhole import plane_inverse_depth, ray_grid
from simradar.camera.shading import (ASPHALT_ALBEDO, GROUND_ALBEDO, MARKING_ALBEDO, SKY_GRADIENT_RAD, SKY_HORIZON,
                                     SKY_ZENITH, haze_fraction, lambert, sun_direction)

NOISE_MARGIN_PX = 64  # the noise tile is this much larger than the image; frames use a random offset into it
NOISE_TILE_SEED = 20240917  # fixed: the tile is part of the camera model, the per-frame offset comes from the rng


@dataclass(frozen=True)
class CameraConstants:
    """Per-camera precomputed arrays (read-only)."""

    u_px: np.ndarray  # (W,) float32 pixel column coordinates
    v_px: np.ndarray  # (H,) float32 pixel row coordinates
    ground_inverse_depth: np.ndarray  # (H, W) float32: 1 / depth of the ego's ground plane, 0 where the ray misses it
    background_rgb: np.ndarray  # (H, W, 3) uint8: sky gradient above the horizon, hazed off-road ground below
    asphalt_rgb: np.ndarray  # (H, W, 3) uint8: hazed asphalt wherever the ground is
    marking_rgb: np.ndarray  # (H, W, 3) uint8: hazed lane paint wherever the ground is
    noise_tile: np.ndarray | None  # (H + margin, W + margin, 3) uint8 noise around noise_offset_dn, None if sigma = 0
    noise_offset_dn: int  # mean of the noise tile, taken off when the tile is added
    ground_row0: int  # first image row with ground in it (H if none): road and markings lie below it


def _image(rgb: np.ndarray) -> np.ndarray:
    out = np.clip(np.round(rgb), 0, 255).astype(np.uint8)
    out.flags.writeable = False
    return out


# The modules whose code computes the constants (their source is part of the disk cache's key).
COMPUTED_BY = ("simradar.camera.background", "simradar.camera.pinhole", "simradar.camera.shading",
               "simradar.camera.config", "simradar.geometry")


@functools.lru_cache(maxsize=8)
def camera_constants(camera: CameraConfig) -> CameraConstants:
    """The constants of `camera` (cached in memory, CameraConfig being frozen and hashable, and on disk)."""
    arrays = cached_arrays("camera_constants", camera.model_dump_json(), COMPUTED_BY, lambda: _constants(camera))
    return CameraConstants(
        u_px=arrays["u_px"],
        v_px=arrays["v_px"],
        ground_inverse_depth=arrays["ground_inverse_depth"],
        background_rgb=arrays["background_rgb"],
        asphalt_rgb=arrays["asphalt_rgb"],
        marking_rgb=arrays["marking_rgb"],
        noise_tile=arrays.get("noise_tile"),
        noise_offset_dn=int(arrays["noise_offset_dn"]),
        ground_row0=int(arrays["ground_row0"]),
    )


def _constants(camera: CameraConfig) -> dict[str, np.ndarray]:
    """The arrays of `camera_constants` (the integers as 0-d arrays; no noise_tile where sigma is 0)."""
    w, h = camera.width_px, camera.height_px
    k = camera.intrinsic
    extrinsic = camera.extrinsic  # camera -> ego
    u = np.arange(w, dtype=np.float32)
    v = np.arange(h, dtype=np.float32)
    # Ground: ego z = 0, i.e. n . p = d in the camera frame with n = R^T e_z and d = -t_z.
    up_camera = extrinsic.rotation.T @ np.array([0.0, 0.0, 1.0])
    a, b, c = plane_inverse_depth(up_camera, np.array([-extrinsic.translation_m[2]]), k)[0]
    ground_inv = (v[:, None].astype(float) * b + c) + u[None, :].astype(float) * a
    ground_inv = np.where(ground_inv > 0, ground_inv, 0.0)

    # Ray of each pixel in the ego frame (camera-frame z = 1): its length gives the range to the ground, its
    # direction the sky's elevation. Images are built one channel at a time from (H, W) planes.
    ray_x, ray_y, ray_z = ray_grid(k, extrinsic.rotation, (w, h))
    with np.errstate(divide="ignore"):
        range_m = np.where(ground_inv > 0, np.sqrt(ray_x * ray_x + ray_y * ray_y + ray_z * ray_z) / ground_inv, np.inf)
    sky_t = np.clip(np.arctan2(ray_z, np.hypot(ray_x, ray_y)) / SKY_GRADIENT_RAD, 0.0, 1.0)
    render = camera.render
    haze = haze_fraction(range_m, render)
    sun = sun_direction(render.sun_azimuth_deg, render.sun_elevation_deg)
    light = lambert(np.array([0.0, 0.0, 1.0]), sun, render.ambient)

    def ground_image(albedo: np.ndarray, sky_above: bool = False) -> np.ndarray:
        """Flat ground of `albedo` under the configured sun, faded into the horizon colour by distance (where
        `sky_above`: the sky gradient, horizon to zenith colour by elevation, where no ground), rounded to uint8."""
        out = np.empty((h, w, 3), np.uint8)
        for ch in range(3):
            plane = (1 - haze) * (albedo[ch] * light) + haze * SKY_HORIZON[ch]
            if sky_above:
                plane = np.where(ground_inv > 0, plane, (1 - sky_t) * SKY_HORIZON[ch] + sky_t * SKY_ZENITH[ch])
            out[..., ch] = np.clip(np.round(plane), 0, 255)
        out.flags.writeable = False
        return out

    sigma = render.noise_sigma_dn
    tile, offset = None, 0
    if sigma > 0:
        offset = int(np.ceil(3 * sigma))
        shape = (h + NOISE_MARGIN_PX, w + NOISE_MARGIN_PX, 3)
        noise = np.random.default_rng(NOISE_TILE_SEED).standard_normal(shape, dtype=np.float32)  # float32: 3x faster
        noise *= np.float32(sigma)
        noise += np.float32(offset)
        tile = _image(np.clip(noise, 0, 2 * offset, out=noise))
    ground_inv32 = ground_inv.astype(np.float32)
    arrays = {
        "u_px": u,
        "v_px": v,
        "ground_inverse_depth": ground_inv32,
        "background_rgb": ground_image(GROUND_ALBEDO, sky_above=True),
        "asphalt_rgb": ground_image(ASPHALT_ALBEDO),
        "marking_rgb": ground_image(MARKING_ALBEDO),
        "noise_offset_dn": np.array(offset),
        "ground_row0": np.array(int(np.argmax(ground_inv32.max(axis=1) > 0)) if (ground_inv32 > 0).any() else h),
    }
    if tile is not None:
        arrays["noise_tile"] = tile
    return arrays
