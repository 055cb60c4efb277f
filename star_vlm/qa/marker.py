"""The red arrow marker: its tip is exactly the queried pixel, its body lies on the side with room in the image."""
from __future__ import annotations

import cv2
import numpy as np

from star_vlm.config import MarkerSection

# Tail directions tried in order (image x right, y down): up-right first, then the other diagonals.
_DIRECTIONS = np.array([(1.0, -1.0), (-1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]) / np.sqrt(2.0)


def arrow_direction(pixel: tuple[int, int], width_px: int, height_px: int, length_px: int) -> np.ndarray:
    """Unit vector tip -> tail: the first diagonal whose tail stays inside the image (else the one with most room)."""
    tip = np.asarray(pixel, dtype=float)
    tails = tip + _DIRECTIONS * length_px
    room = np.minimum.reduce([tails[:, 0], width_px - 1 - tails[:, 0], tails[:, 1], height_px - 1 - tails[:, 1]])
    inside = np.flatnonzero(room >= 0)
    return _DIRECTIONS[inside[0] if len(inside) else int(np.argmax(room))]


def draw_arrow(image_rgb: np.ndarray, pixel: tuple[int, int], marker: MarkerSection = MarkerSection()) -> np.ndarray:
    """A copy of an (H, W, 3) uint8 RGB image with a red arrow whose tip is at pixel (x, y)."""
    out = np.ascontiguousarray(image_rgb).copy()
    h, w = out.shape[:2]
    x, y = int(pixel[0]), int(pixel[1])
    back = arrow_direction((x, y), w, h, marker.length_px)
    perp = np.array([-back[1], back[0]])
    tip = np.array([x, y], dtype=float)
    base = tip + back * marker.head_px
    head = np.rint([tip, base + perp * marker.head_px / 2, base - perp * marker.head_px / 2]).astype(np.int32)
    tail = np.rint(tip + back * marker.length_px).astype(int)
    shaft_start = np.rint(base - back).astype(int)
    color = tuple(int(c) for c in marker.color_rgb)
    cv2.line(out, tuple(shaft_start), tuple(tail), color, marker.thickness_px, lineType=cv2.LINE_8)
    cv2.fillPoly(out, [head], color, lineType=cv2.LINE_8)
    out[y, x] = color  # the tip pixel itself, whatever the polygon rasteriser decides at a vertex
    return out
