"""What is constant for one camera on flat ground: pixel coordinates, the ground's inverse depth, the shaded
background images (sky, off-road ground, asphalt, markings) and a sensor-noise tile. Computed once per CameraConfig."""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from simradar.camera.config import CameraConfig
from simradar.camera.pinhole import pixels_to_rays, plane_inverse_depth
from simradar.camera.shading import ASPHALT_ALBEDO, GROUND_ALBEDO, MARKING_ALBEDO, ground_rgb, sky_rgb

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


@functools.lru_cache(maxsize=8)
def camera_constants(camera: CameraConfig) -> CameraConstants:
    """The constants of `camera` (cached: CameraConfig is frozen and hashable)."""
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
    is_ground = (ground_inv > 0)[..., None]

    uu, vv = np.meshgrid(u, v)
    rays = pixels_to_rays(np.stack([uu.ravel(), vv.ravel()], axis=-1), k).reshape(h, w, 3)  # z = 1
    with np.errstate(divide="ignore"):
        range_m = np.where(ground_inv > 0, np.linalg.norm(rays, axis=-1) / ground_inv, np.inf)
    rays_ego = rays @ extrinsic.rotation.T
    elevation = np.arctan2(rays_ego[..., 2], np.hypot(rays_ego[..., 0], rays_ego[..., 1]))
    render = camera.render
    background = np.where(is_ground, ground_rgb(GROUND_ALBEDO, range_m, render), sky_rgb(elevation))

    sigma = render.noise_sigma_dn
    tile, offset = None, 0
    if sigma > 0:
        offset = int(np.ceil(3 * sigma))
        shape = (h + NOISE_MARGIN_PX, w + NOISE_MARGIN_PX, 3)
        noise = np.random.default_rng(NOISE_TILE_SEED).normal(offset, sigma, shape)
        tile = _image(np.clip(noise, 0, 2 * offset))
    ground_inv32 = ground_inv.astype(np.float32)
    for a in (ground_inv32, u, v):
        a.flags.writeable = False
    return CameraConstants(
        u_px=u,
        v_px=v,
        ground_inverse_depth=ground_inv32,
        background_rgb=_image(background),
        asphalt_rgb=_image(ground_rgb(ASPHALT_ALBEDO, range_m, render)),
        marking_rgb=_image(ground_rgb(MARKING_ALBEDO, range_m, render)),
        noise_tile=tile,
        noise_offset_dn=offset,
        ground_row0=int(np.argmax(ground_inv32.max(axis=1) > 0)) if (ground_inv32 > 0).any() else h,
    )
