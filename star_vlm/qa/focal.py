"""Focal-length unification: resize each image by s = f_norm / fx so that its focal length becomes f_norm pixels.

Pixel centres sit at integer coordinates (pixel i covers [i - 0.5, i + 0.5]), so resizing by s maps
u' = (u + 0.5) s - 0.5, and the intrinsic becomes fx' = s fx = f_norm, cx' = (cx + 0.5) s - 0.5. OpenCV's resize
with explicit fx = fy = s uses exactly this map (the output size is round(W s) x round(H s)).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class FocalMap:
    scale: float  # working-resolution pixels per original pixel
    width_px: int  # working resolution
    height_px: int


def focal_map(fx_px: float, width_px: int, height_px: int, f_norm_px: float = 1000.0) -> FocalMap:
    scale = float(f_norm_px) / float(fx_px)
    return FocalMap(scale, int(round(width_px * scale)), int(round(height_px * scale)))


def to_working_px(uv_px: np.ndarray, scale: float) -> np.ndarray:
    """(N, 2) original pixels -> working-resolution pixels (continuous)."""
    return (np.asarray(uv_px, dtype=float) + 0.5) * scale - 0.5


def to_original_px(uv_working_px: np.ndarray, scale: float) -> np.ndarray:
    """Inverse of to_working_px."""
    return (np.asarray(uv_working_px, dtype=float) + 0.5) / scale - 0.5


def working_pixels(uv_px: np.ndarray, fmap: FocalMap) -> np.ndarray:
    """(N, 2) int: the working-resolution pixel (x, y) holding each original point, clipped into the image."""
    uv = np.rint(to_working_px(uv_px, fmap.scale)).astype(np.int64)
    uv[:, 0] = np.clip(uv[:, 0], 0, fmap.width_px - 1)
    uv[:, 1] = np.clip(uv[:, 1], 0, fmap.height_px - 1)
    return uv.reshape(-1, 2)


def working_intrinsic(intrinsic: np.ndarray, scale: float) -> np.ndarray:
    """(3, 3) intrinsic of the resized image."""
    out = np.array(intrinsic, dtype=float)
    out[0, 0] *= scale
    out[1, 1] *= scale
    out[0, 2] = (out[0, 2] + 0.5) * scale - 0.5
    out[1, 2] = (out[1, 2] + 0.5) * scale - 0.5
    return out


def resize_to_working(image: np.ndarray, fmap: FocalMap, shrink_filter: str = "linear") -> np.ndarray:
    """Resize an (H, W, 3) image to the working resolution (bilinear; `shrink_filter` "area" when shrinking)."""
    interpolation = cv2.INTER_AREA if fmap.scale < 1 and shrink_filter == "area" else cv2.INTER_LINEAR
    return cv2.resize(image, None, fx=fmap.scale, fy=fmap.scale, interpolation=interpolation)
