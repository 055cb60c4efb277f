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


def occlusion_keep_mask_batch(uv_px: np.ndarray, depth_m: np.ndarray, group: np.ndarray, radius_px: float = 30.0,
                              depth_margin_m: float = 0.3, mode: str = "nearest") -> np.ndarray:
    """`occlusion_keep_mask` of many keyframes in one k-d tree: (N,) bool, group (N,) the keyframe of each point.

    The keyframes sit side by side along u, more than the radius apart, in one tree that proposes the candidate
    pairs; their distances are then recomputed from the unshifted pixels, so the shift never rounds a verdict.
    "nearest" looks only at pairs within the radius: a nearest neighbour farther away never occludes.
    """
    if mode not in ("nearest", "any", "off"):
        raise ValueError(f"occlusion mode '{mode}' unknown; valid: nearest, any, off")
    n = len(depth_m)
    if mode == "off" or n < 2:
        return np.ones(n, dtype=bool)
    span = np.ptp(uv_px[:, 0]) + 2.0 * radius_px + 1.0
    shifted = np.column_stack([uv_px[:, 0] + group * span, uv_px[:, 1]])  # keyframes side by side along u
    tree = cKDTree(shifted, balanced_tree=False, compact_nodes=False)  # quicker to build; same pairs
    pairs = tree.query_pairs(radius_px * (1 + 1e-9) + 1e-9, output_type="ndarray")  # candidates
    i, j = pairs[:, 0], pairs[:, 1]
    du, dv = uv_px[:, 0][i] - uv_px[:, 0][j], uv_px[:, 1][i] - uv_px[:, 1][j]
    dist = np.sqrt(du * du + dv * dv)  # exact, from the unshifted pixels
    within = dist <= radius_px
    src, dst, dist = np.r_[i[within], j[within]], np.r_[j[within], i[within]], np.r_[dist[within], dist[within]]
    closer = depth_m[dst] < depth_m[src] - depth_margin_m
    occluded = np.zeros(n, dtype=bool)
    if mode == "any":
        occluded[src[closer]] = True
        return ~occluded
    nearest = np.full(n, np.inf)
    np.minimum.at(nearest, src, dist)
    occluded[src[closer & (dist == nearest[src])]] = True  # an exact tie: any of the equally near neighbours
    return ~occluded


def iou_keep_mask_batch(boxes_xyxy: np.ndarray, distance_m: np.ndarray, group: np.ndarray,
                        iou_threshold: float = 0.3) -> np.ndarray:
    """`iou_keep_mask` of many keyframes at once: (M,) bool, group (M,) the keyframe of each box.

    The greedy rule (kept iff no nearer kept box of its keyframe overlaps it by more than the threshold) is solved as
    a fixed point on padded (G, K, K) overlap matrices; its dependencies point only to nearer boxes, so iteration t
    settles rank t and the loop ends after at most K + 1 passes (usually 2-3).
    """
    m = len(distance_m)
    keep = np.zeros(m, dtype=bool)
    if m == 0:
        return keep
    order = np.lexsort((distance_m, group))  # by keyframe, then near to far (stable, as the per-keyframe argsort)
    g = group[order]
    starts = np.flatnonzero(np.r_[True, g[1:] != g[:-1]])
    counts = np.diff(np.r_[starts, m])
    rank = np.arange(m) - np.repeat(starts, counts)
    slot = np.repeat(np.arange(len(starts)), counts)
    padded = np.zeros((len(starts), counts.max(), 4))
    padded[slot, rank] = boxes_xyxy[order]
    present = np.zeros(padded.shape[:2], dtype=bool)
    present[slot, rank] = True
    x0 = np.maximum(padded[:, :, None, 0], padded[:, None, :, 0])
    y0 = np.maximum(padded[:, :, None, 1], padded[:, None, :, 1])
    x1 = np.minimum(padded[:, :, None, 2], padded[:, None, :, 2])
    y1 = np.minimum(padded[:, :, None, 3], padded[:, None, :, 3])
    inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
    area = (padded[..., 2] - padded[..., 0]) * (padded[..., 3] - padded[..., 1])
    union = area[:, :, None] + area[:, None, :] - inter
    iou = np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)
    k = padded.shape[1]
    nearer = np.tril(np.ones((k, k), dtype=bool), -1)  # [i, j]: j is nearer than i
    suppresses = (iou > iou_threshold) & nearer & present[:, None, :] & present[:, :, None]
    kept = present.copy()
    for _ in range(k + 1):
        new = present & ~np.any(suppresses & kept[:, None, :], axis=2)
        if np.array_equal(new, kept):
            break
        kept = new
    keep[order] = kept[slot, rank]
    return keep
