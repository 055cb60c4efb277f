"""PNG scanlines of the 16-bit truth maps in one compiled (numba) pass: each row a filter byte 0 and the samples
big-endian, what `files.png_rows` builds with numpy (a byte-swapping copy) and `truth.depth_png` before it (scale,
clip, mask and cast: four passes over the frame). Same formulas in float32, so the bytes are the same
(tests/export/test_png.py); without numba, `AVAILABLE` is False and the numpy path runs.
"""
from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:  # pragma: no cover - depends on the environment
    numba = None

AVAILABLE = numba is not None


def _depth_rows(depth, scale, rows):
    """rows (H, 2 W + 1) uint8 from depth (H, W) float32: 0 where not depth > 0, else the uint16 of
    min(max(depth * scale + 0.5, 1), 65535) (float32 multiply, then add: truncated like numpy's astype)."""
    height, width = depth.shape
    half, one, top = np.float32(0.5), np.float32(1.0), np.float32(65535.0)
    for y in range(height):
        d, r = depth[y], rows[y]
        r[0] = 0
        for x in range(width):
            v = 0
            if d[x] > 0:
                s = d[x] * scale
                s = s + half
                v = np.uint16(min(max(s, one), top))
            r[1 + 2 * x] = v >> 8
            r[2 + 2 * x] = v & 0xFF


def _u16_rows(image, rows):
    """rows (H, 2 W + 1) uint8 from image (H, W) uint16, big-endian."""
    height, width = image.shape
    for y in range(height):
        m, r = image[y], rows[y]
        r[0] = 0
        for x in range(width):
            r[1 + 2 * x] = m[x] >> 8
            r[2 + 2 * x] = m[x] & 0xFF


if AVAILABLE:
    _depth_rows = numba.njit(cache=True, nogil=True)(_depth_rows)
    _u16_rows = numba.njit(cache=True, nogil=True)(_u16_rows)


def depth_rows(depth_m: np.ndarray, scale: float) -> np.ndarray:
    """(H, W) float32 depth -> (H, 2 W + 1) uint8 scanlines of its uint16 map (see `_depth_rows`)."""
    depth = np.ascontiguousarray(depth_m, dtype=np.float32)
    rows = np.empty((depth.shape[0], 2 * depth.shape[1] + 1), np.uint8)
    _depth_rows(depth, np.float32(scale), rows)
    return rows


def u16_rows(image: np.ndarray) -> np.ndarray:
    """(H, W) uint16 -> (H, 2 W + 1) uint8 scanlines."""
    image = np.ascontiguousarray(image)
    rows = np.empty((image.shape[0], 2 * image.shape[1] + 1), np.uint8)
    _u16_rows(image, rows)
    return rows
