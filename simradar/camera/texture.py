"""Ground grain anchored to the world: a fixed random tile tiled over the global ground plane (z = 0), so that
asphalt moves with the scene like real road texture does (optical flow needs it) instead of staying flat grey.

Pixel -> ground is a homography (a plane seen by a pinhole), so per frame one `cv2.warpPerspective` samples the
tile: image pixel -> ego-frame ground point (per camera, cached) -> global texel (per frame: ego yaw and position
modulo one tile period). The tile is stored pre-repeated over a square that holds every ground point closer
than `max_range_m` for any ego position within one period, so the warp needs no wrapping border (OpenCV's
wrapping warp is an order of magnitude slower). A fade weight (per camera) takes the grain to 0 with range (far
ground is below one texel per pixel: no aliasing), and the grain is added to the RGB in place.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np

from simradar.camera.config import CameraConfig
from simradar.camera.constants_cache import cached_arrays
from simradar.camera.pinhole import ray_grid
from simradar.world import EgoState

TILE_TEXELS = 2048
TEXEL_M = 0.05  # the finest grain on the ground, m; the tile repeats every 102.4 m
TILE_SEED = 1701  # fixed: the road's grain is part of the world model
TILE_LEVELS = 127.0  # the repeated tile is stored as uint8 128 + TILE_LEVELS * value / max|value|
TILE_ZERO = 128


@dataclass(frozen=True)
class GroundGrain:
    row0: int  # first textured image row
    ego_ground_from_pixel: np.ndarray  # (3, 3) homography: (u, v - row0, 1) -> homogeneous ego-frame ground (x, y) m
    weight: np.ndarray  # (rows, W) float32 grain amplitude in DN per stored tile level (0 beyond max_range_m)
    bias: np.ndarray  # (rows, W) float32 TILE_ZERO * weight: the weight times the stored zero level
    bias_less_128: np.ndarray  # (rows, W) float32 bias - 128
    repeated: np.ndarray  # (S, S) uint8: the tile repeated, texel (i, j) at tile texel ((i, j) - origin) mod TILE
    origin_texels: int  # repeated-tile texel of the global ground point (0, 0) + k periods

    @property
    def tile(self) -> np.ndarray:
        """(TILE_TEXELS, TILE_TEXELS) float32, zero mean, unit std (computed on first use: the frames need only
        `repeated`)."""
        return _cached_tile()


def _tile() -> np.ndarray:
    """A seamless (TILE_TEXELS, TILE_TEXELS) zero-mean, unit-std tile: white noise at five octaves (texel x 1, 2,
    4, 8, 16) of equal amplitude, like asphalt grain plus patches, so there is texture at every viewing distance."""
    rng = np.random.default_rng(TILE_SEED)
    tile = np.zeros((TILE_TEXELS, TILE_TEXELS), np.float32)
    for octave in range(5):
        factor = 2**octave
        cells = TILE_TEXELS // factor
        pad = 2  # wrapped cells around the coarse grid keep the upsampled tile seamless
        coarse = np.pad(rng.normal(0.0, 1.0, (cells, cells)).astype(np.float32), pad, mode="wrap")
        fine = cv2.resize(coarse, None, fx=factor, fy=factor, interpolation=cv2.INTER_CUBIC)
        offset = pad * factor
        tile += fine[offset : offset + TILE_TEXELS, offset : offset + TILE_TEXELS]
    return ((tile - tile.mean()) / tile.std()).astype(np.float32)


@functools.lru_cache(maxsize=1)
def _cached_tile() -> np.ndarray:
    tile = _tile()
    tile.flags.writeable = False
    return tile


def _repeated_tile(reach: int) -> dict[str, np.ndarray]:
    """The tile's stored levels repeated with a wrapped border of `reach` texels, and the tile's peak |value|."""
    tile = _tile()
    peak = np.abs(tile).max()
    levels = np.round(TILE_ZERO + TILE_LEVELS * tile / peak).astype(np.uint8)
    # Texel (i, j) of the repeated tile is tile texel ((i, j) - reach) mod TILE_TEXELS: a wrapped pad, whole rows
    # and blocks copied at a time (fancy indexing of the 15 M texels costs several times more at every start-up).
    repeats = -(-reach // TILE_TEXELS)  # whole tiles on each side (1 unless the reach passes one tile)
    repeated = np.tile(levels, (2 * repeats + 1, 2 * repeats + 1))
    first = repeats * TILE_TEXELS - reach
    size = TILE_TEXELS + 2 * reach
    return {"repeated": np.ascontiguousarray(repeated[first : first + size, first : first + size]),
            "tile_peak": np.array(peak)}


@functools.lru_cache(maxsize=4)
def _grain_tile(reach: int) -> dict[str, np.ndarray]:
    """`_repeated_tile(reach)`, cached in memory and on disk."""
    return cached_arrays("grain_tile", str(reach), ("simradar.camera.texture",), lambda: _repeated_tile(reach))


COMPUTED_BY = ("simradar.camera.texture", "simradar.camera.pinhole", "simradar.camera.config", "simradar.geometry")


@functools.lru_cache(maxsize=8)
def ground_grain(camera: CameraConfig, amplitude_dn: float = 14.0, max_range_m: float = 45.0) -> GroundGrain | None:
    """The textured band of `camera`, or None if no ground closer than `max_range_m` is in view (cached in memory
    and on disk, `constants_cache`; the arrays are read-only)."""
    parameters = f"{camera.model_dump_json()} {amplitude_dn!r} {max_range_m!r}"
    a = cached_arrays("ground_grain", parameters, COMPUTED_BY, lambda: _grain_arrays(camera, amplitude_dn, max_range_m))
    if "no_ground" in a:
        return None
    reach = int(a["origin_texels"])
    return GroundGrain(int(a["row0"]), a["ego_ground_from_pixel"], a["weight"], a["bias"], a["bias_less_128"],
                       _grain_tile(reach)["repeated"], reach)


def _grain_arrays(camera: CameraConfig, amplitude_dn: float, max_range_m: float) -> dict[str, np.ndarray]:
    """The per-camera fields of `ground_grain`'s GroundGrain as arrays (integers 0-d; the repeated tile is shared
    by every camera with the same reach); only `no_ground` if no ground is in reach."""
    w, h = camera.width_px, camera.height_px
    ray_x, ray_y, ray_z = ray_grid(camera.intrinsic, camera.extrinsic.rotation, (w, h))  # ego frame
    centre_m = camera.extrinsic.translation_m
    height_m = centre_m[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ray_z < 0, -height_m / ray_z, np.inf)  # ray parameter to z = 0
    range_m = t * np.sqrt(ray_x * ray_x + ray_y * ray_y + ray_z * ray_z)
    rows = np.flatnonzero((range_m < max_range_m).any(axis=1))
    if len(rows) == 0:
        return {"no_ground": np.zeros(0)}
    row0 = int(rows[0])
    # ray_ego(u, v) = A (u, v, 1); its ground point c + t ray with t = -h / ray_z is, in homogeneous form,
    # (c_x ray_z - h ray_x, c_y ray_z - h ray_y, ray_z); negated so that the last coordinate is > 0 on the ground.
    a = camera.extrinsic.rotation @ np.linalg.inv(camera.intrinsic) @ np.array([[1, 0, 0], [0, 1, row0], [0, 0, 1.0]])
    homography = -np.stack([centre_m[0] * a[2] - height_m * a[0], centre_m[1] * a[2] - height_m * a[1], a[2]])
    fade = np.clip(1.0 - range_m[row0:] / max_range_m, 0.0, 1.0)
    # Ground points in reach lie within max_range_m (+ the camera's offset from the ego origin) of the ego.
    reach = int(np.ceil((max_range_m + np.hypot(centre_m[0], centre_m[1])) / TEXEL_M)) + 2
    peak = _grain_tile(reach)["tile_peak"][()]  # np.float32, as np.abs(tile).max()
    weight = (amplitude_dn * fade * peak / TILE_LEVELS).astype(np.float32)
    bias = weight * np.float32(TILE_ZERO)
    return {"row0": np.array(row0), "ego_ground_from_pixel": homography, "weight": weight, "bias": bias,
            "bias_less_128": bias - np.float32(128.0), "origin_texels": np.array(reach)}


def _levels(grain: GroundGrain, ego: EgoState) -> np.ndarray:
    """(rows, W) uint8 stored tile levels under each pixel of the band for this ego pose (TILE_ZERO off the tile)."""
    c, s = np.cos(ego.yaw_global_rad), np.sin(ego.yaw_global_rad)
    # The tile is periodic: only the ego position modulo one period matters.
    period_m = TILE_TEXELS * TEXEL_M
    px, py = (float(v) % period_m / TEXEL_M + grain.origin_texels for v in ego.position_global_m[:2])
    # ego ground (m) -> repeated-tile texels: rotate by the ego yaw, scale, shift by the ego position.
    texel_from_ego = np.array([[c / TEXEL_M, -s / TEXEL_M, px], [s / TEXEL_M, c / TEXEL_M, py], [0.0, 0.0, 1.0]])
    rows, width = grain.weight.shape
    return cv2.warpPerspective(grain.repeated, texel_from_ego @ grain.ego_ground_from_pixel, (width, rows),
                               flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_CONSTANT,
                               borderValue=TILE_ZERO)


def grain_levels(ego: EgoState, camera: CameraConfig) -> tuple[np.ndarray, GroundGrain] | None:
    """The stored tile levels (rows, W) uint8 under the ground band for this ego pose and the camera's GroundGrain
    (for the compiled pass, `simradar.camera.fast.ground_pass`), or None if no ground is textured."""
    grain = ground_grain(camera)
    return None if grain is None else (_levels(grain, ego), grain)


def grain_offset_dn(ego: EgoState, camera: CameraConfig) -> np.ndarray | None:
    """(rows, W) float32 signed grain of the ground band (rows from `ground_grain(camera).row0`), DN."""
    grain = ground_grain(camera)
    if grain is None:
        return None
    return cv2.subtract(cv2.multiply(_levels(grain, ego), grain.weight, dtype=cv2.CV_32F), grain.bias)


def add_ground_grain(rgb: np.ndarray, ego: EgoState, camera: CameraConfig) -> None:
    """Add the world-anchored grain to the ground band of `rgb` (H, W, 3) uint8, in place (saturating)."""
    grain = ground_grain(camera)
    if grain is None:
        return
    # The signed offset + 128 as uint8 (the grain stays far below +-127 DN), then one saturating pass per pixel:
    # band + (offset + 128) - 128.
    shifted = cv2.subtract(cv2.multiply(_levels(grain, ego), grain.weight, dtype=cv2.CV_32F), grain.bias_less_128,
                           dtype=cv2.CV_8U)
    band = rgb[grain.row0:]  # a view: the pass writes into rgb
    cv2.addWeighted(band, 1.0, cv2.cvtColor(shifted, cv2.COLOR_GRAY2RGB), 1.0, -128.0, dst=band)
