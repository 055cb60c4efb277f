"""Occlusion filters: the paper's nearest-neighbour radar filter and its IoU filter on projected boxes.

Radar (paper, STAR-Bench): for each projected point, its nearest neighbour in image coordinates; if that neighbour
is within N px and closer in depth by more than tau, the point is occluded. Variant "any": any neighbour within N
that is closer by more than tau occludes it. Distances are inclusive (<= N). Pure numpy + scipy, no loops per point.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def occlusion_keep_mask(uv_px: np.ndarray, depth_m: np.ndarray, radius_px: float = 30.0,
                        depth_margin_m: float = 0.3, mode: str = "nearest") -> np.ndarray:
    """(N,) bool: True where the point is kept (not occluded). uv_px (N, 2) image pixels, depth_m (N,)."""
    n = len(depth_m)
    if mode == "off" or n < 2:
        return np.ones(n, dtype=bool)
    tree = cKDTree(uv_px)
    if mode == "nearest":
        dist, idx = tree.query(uv_px, k=2)  # (N, 2): normally self first; for duplicates pick the other one
        other = np.where(idx[:, 0] == np.arange(n), idx[:, 1], idx[:, 0])
        other_dist = np.where(idx[:, 0] == np.arange(n), dist[:, 1], dist[:, 0])
        occluded = (other_dist <= radius_px) & (depth_m[other] < depth_m - depth_margin_m)
        return ~occluded
    if mode == "any":
        pairs = tree.query_pairs(radius_px, output_type="ndarray")  # (P, 2), i < j, distance <= radius
        i, j = pairs[:, 0], pairs[:, 1]
        occluded = np.zeros(n, dtype=bool)
        occluded[i[depth_m[j] < depth_m[i] - depth_margin_m]] = True
        occluded[j[depth_m[i] < depth_m[j] - depth_margin_m]] = True
        return ~occluded
    raise ValueError(f"occlusion mode '{mode}' unknown; valid: nearest, any, off")


def box_iou(a_xyxy: np.ndarray, b_xyxy: np.ndarray) -> np.ndarray:
    """(A, B) IoU of axis-aligned boxes (x0, y0, x1, y1) in pixels."""
    x0 = np.maximum(a_xyxy[:, None, 0], b_xyxy[None, :, 0])
    y0 = np.maximum(a_xyxy[:, None, 1], b_xyxy[None, :, 1])
    x1 = np.minimum(a_xyxy[:, None, 2], b_xyxy[None, :, 2])
    y1 = np.minimum(a_xyxy[:, None, 3], b_xyxy[None, :, 3])
    inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
    area_a = (a_xyxy[:, 2] - a_xyxy[:, 0]) * (a_xyxy[:, 3] - a_xyxy[:, 1])
    area_b = (b_xyxy[:, 2] - b_xyxy[:, 0]) * (b_xyxy[:, 3] - b_xyxy[:, 1])
    union = area_a[:, None] + area_b[None, :] - inter
    return np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)


def iou_keep_mask(boxes_xyxy: np.ndarray, distance_m: np.ndarray, iou_threshold: float = 0.3) -> np.ndarray:
    """(M,) bool: boxes visited near to far; a box is dropped if its IoU with a nearer kept box exceeds the threshold."""
    m = len(distance_m)
    keep = np.zeros(m, dtype=bool)
    if m == 0:
        return keep
    order = np.argsort(distance_m, kind="stable")
    iou = box_iou(boxes_xyxy[order], boxes_xyxy[order])  # (M, M) in near-to-far order
    kept_sorted = np.zeros(m, dtype=bool)
    for rank in range(m):  # greedy: inherently sequential, one vector test per box
        kept_sorted[rank] = not np.any(iou[rank, :rank][kept_sorted[:rank]] > iou_threshold)
    keep[order] = kept_sorted
    return keep
