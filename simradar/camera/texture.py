"""Ground grain anchored to the world: a fixed random tile tiled over the global ground plane (z = 0), so that
asphalt moves with the scene like real road texture does (optical flow needs it) instead of staying flat grey.

Per camera (cached): the ego-frame ground point of each pixel in the textured band (ground closer than
`max_range_m`) and a fade weight that goes to 0 with range (far ground is below one texel per pixel: no
aliasing). Per frame: those points move with the ego pose into the global frame and index the tile (cv2.remap,
wrapping), and the grain is added to the RGB in place.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np

from simradar.camera.config import CameraConfig
from simradar.camera.pinhole import pixels_to_rays
from simradar.world import EgoState

TILE_TEXELS = 512
TEXEL_M = 0.06  # one tile texel on the ground, m (the tile repeats every 30.72 m)
TILE_SEED = 1701  # fixed: the road's grain is part of the world model


@dataclass(frozen=True)
class GroundGrain:
    row0: int  # first textured image row
    ground_x_ego_texels: np.ndarray  # (rows, W) float32 ego-frame ground x of each pixel, in texels
    ground_y_ego_texels: np.ndarray  # (rows, W) float32
    weight: np.ndarray  # (rows, W) float32 grain amplitude in DN per unit tile value
    tile: np.ndarray  # (TILE_TEXELS, TILE_TEXELS) float32, zero mean, unit std


@functools.lru_cache(maxsize=8)
def ground_grain(camera: CameraConfig, amplitude_dn: float = 14.0, max_range_m: float = 45.0) -> GroundGrain | None:
    """The textured band of `camera`, or None if no ground closer than `max_range_m` is in view."""
    w, h = camera.width_px, camera.height_px
    uu, vv = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    rays_ego = pixels_to_rays(np.stack([uu.ravel(), vv.ravel()], -1), camera.intrinsic) @ camera.extrinsic.rotation.T
    rays_ego = rays_ego.reshape(h, w, 3)
    height_m = camera.extrinsic.translation_m[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(rays_ego[..., 2] < 0, -height_m / rays_ego[..., 2], np.inf)  # ray parameter to z = 0
    range_m = t * np.linalg.norm(rays_ego, axis=-1)
    rows = np.flatnonzero((range_m < max_range_m).any(axis=1))
    if len(rows) == 0:
        return None
    row0 = int(rows[0])
    band = slice(row0, h)
    t_band = np.where(np.isfinite(t[band]), t[band], 0.0)
    ground = camera.extrinsic.translation_m + rays_ego[band] * t_band[..., None]
    fade = np.clip(1.0 - range_m[band] / max_range_m, 0.0, 1.0)
    rng = np.random.default_rng(TILE_SEED)
    pad = 8  # blur a wrapped copy so the tile stays seamless
    noise = np.pad(rng.normal(0.0, 1.0, (TILE_TEXELS, TILE_TEXELS)).astype(np.float32), pad, mode="wrap")
    tile = cv2.GaussianBlur(noise, (0, 0), 1.2)[pad:-pad, pad:-pad]
    tile = (tile - tile.mean()) / tile.std()
    return GroundGrain(row0, (ground[..., 0] / TEXEL_M).astype(np.float32), (ground[..., 1] / TEXEL_M).astype(np.float32),
                       (amplitude_dn * fade).astype(np.float32), tile.astype(np.float32))


def add_ground_grain(rgb: np.ndarray, ego: EgoState, camera: CameraConfig) -> None:
    """Add the world-anchored grain to the ground band of `rgb` (H, W, 3) uint8, in place."""
    grain = ground_grain(camera)
    if grain is None:
        return
    c, s = np.cos(ego.yaw_global_rad), np.sin(ego.yaw_global_rad)
    # The tile is periodic: only the ego position modulo one period matters (keeps remap's coordinates small).
    period_m = TILE_TEXELS * TEXEL_M
    px, py = (float(v) % period_m / TEXEL_M for v in ego.position_global_m[:2])
    gx, gy = grain.ground_x_ego_texels, grain.ground_y_ego_texels
    map_x = cv2.addWeighted(gx, c, gy, -s, px)
    map_y = cv2.addWeighted(gx, s, gy, c, py)
    values = cv2.remap(grain.tile, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
    offset = cv2.multiply(values, grain.weight)
    band = rgb[grain.row0:]  # a view: saturating uint8 adds write into rgb
    brighter = cv2.cvtColor(cv2.convertScaleAbs(cv2.max(offset, 0.0)), cv2.COLOR_GRAY2RGB)
    darker = cv2.cvtColor(cv2.convertScaleAbs(cv2.min(offset, 0.0)), cv2.COLOR_GRAY2RGB)
    cv2.add(band, brighter, dst=band)
    cv2.subtract(band, darker, dst=band)
