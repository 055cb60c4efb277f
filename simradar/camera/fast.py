"""Compiled (numba) full-frame passes of `simradar.camera.render`, each one pass over the pixels with no temporaries:

  `ground_pass`  background, road and marking colours picked by their masks, plus the world-anchored ground grain
                 (what render.py's numpy path does with a copy, two masked copies and texture.add_ground_grain);
  `finish_pass`  depth = 1 / inverse depth (0 where nothing) and RGB = exposure * RGB + sensor noise, saturated
                 (cv2.divide + cv2.threshold + cv2.addWeighted in the numpy path).

Optional: without numba, `AVAILABLE` is False and render.py runs its numpy/OpenCV path, the reference. Same inputs,
same formulas in float32 with round-half-to-even like OpenCV's saturate_cast: the ground pass and the depth are
bit-exact; the exposure pass agrees to 1 DN (OpenCV may fuse the multiply-add), which the tests check.
"""
from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:  # pragma: no cover - depends on the environment
    numba = None

AVAILABLE = numba is not None
_FLOAT32_MAX = float(np.finfo(np.float32).max)


def _ground_pass(out, background, asphalt, marking, road, markings, row0, levels, grain_row0, weight, bias_less_128):
    """out (H, W, 3) uint8 = background; from row `row0` asphalt where `road`, paint where `markings` (band masks,
    rows from row0); from row `grain_row0` (>= row0) plus the grain: sat(band + sat(round(levels * weight -
    bias_less_128)) - 128) (levels (rows, W) uint8, weight and bias (rows, W) float32). `levels` is None-free:
    with no grain its shape has 0 rows."""
    height, width = out.shape[0], out.shape[1]
    grain_rows = levels.shape[0]
    for y in range(height):
        for x in range(width):
            if y >= row0 and markings[y - row0, x]:
                src = marking
            elif y >= row0 and road[y - row0, x]:
                src = asphalt
            else:
                src = background
            g = y - grain_row0
            if 0 <= g < grain_rows:
                s = np.rint(np.float32(levels[g, x]) * weight[g, x] - bias_less_128[g, x])
                s = min(max(s, np.float32(0.0)), np.float32(255.0)) - np.float32(128.0)
                for c in range(3):
                    out[y, x, c] = np.uint8(min(max(np.float32(src[y, x, c]) + s, np.float32(0.0)), np.float32(255.0)))
            else:
                for c in range(3):
                    out[y, x, c] = src[y, x, c]


def _finish_pass(rgb, inverse_depth, depth, exposure, noise, dy, dx, offset):
    """In place: depth (H, W) float32 = 1 / inverse_depth (0 where that is 0 or the reciprocal overflows); rgb =
    sat(round(exposure * rgb + noise[dy + y, dx + x] - offset)) (noise uint8; a (0, 0, 3) noise: no noise, the
    result sat(round(exposure * rgb)) like cv2.convertScaleAbs)."""
    height, width = rgb.shape[0], rgb.shape[1]
    gain = np.float32(exposure)
    bias = np.float32(-offset)
    has_noise = noise.shape[0] > 0
    one = np.float32(1.0)
    for y in range(height):
        for x in range(width):
            d = one / inverse_depth[y, x] if inverse_depth[y, x] != 0 else np.float32(0.0)
            depth[y, x] = d if d <= _FLOAT32_MAX else np.float32(0.0)
            for c in range(3):
                v = np.float32(rgb[y, x, c]) * gain
                if has_noise:
                    v = v + np.float32(noise[dy + y, dx + x, c]) + bias
                v = np.rint(v)
                rgb[y, x, c] = np.uint8(min(max(v, np.float32(0.0)), np.float32(255.0)))


if AVAILABLE:
    _ground_pass = numba.njit(cache=True, nogil=True)(_ground_pass)
    _finish_pass = numba.njit(cache=True, nogil=True)(_finish_pass)

_NO_NOISE = np.zeros((0, 0, 3), np.uint8)
_NO_GRAIN_U8 = np.zeros((0, 1), np.uint8)
_NO_GRAIN_F32 = np.zeros((0, 1), np.float32)


def ground_pass(out: np.ndarray, background: np.ndarray, asphalt: np.ndarray, marking: np.ndarray, road: np.ndarray,
                markings: np.ndarray, row0: int, grain) -> None:
    """See `_ground_pass`; `grain` is (levels, GroundGrain) or None."""
    if grain is None:
        _ground_pass(out, background, asphalt, marking, road, markings, row0, _NO_GRAIN_U8, out.shape[0],
                     _NO_GRAIN_F32, _NO_GRAIN_F32)
    else:
        levels, g = grain
        _ground_pass(out, background, asphalt, marking, road, markings, row0, levels, g.row0, g.weight,
                     g.bias_less_128)


def finish_pass(rgb: np.ndarray, inverse_depth: np.ndarray, depth: np.ndarray, exposure: float,
                noise: np.ndarray | None, dy: int, dx: int, offset: int) -> None:
    """See `_finish_pass`; `noise` None: no sensor noise."""
    _finish_pass(rgb, inverse_depth, depth, float(exposure), _NO_NOISE if noise is None else noise, int(dy), int(dx),
                 float(offset))
