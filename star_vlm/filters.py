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


def _candidate_pairs(uv_px: np.ndarray, group: np.ndarray, reach_px: float) -> tuple[np.ndarray, np.ndarray]:
    """(i, j) index pairs, i != j, of every two points of the same group with |du| <= reach and |dv| <= reach
    (a superset of the pairs within reach): sort and sweep along u with the groups laid side by side."""
    span = np.ptp(uv_px[:, 0]) + 2.0 * reach_px + 1.0
    key = uv_px[:, 0] + group * span  # group g occupies [g * span, g * span + ptp]: never within reach of another
    order = np.argsort(key, kind="stable")
    key, v = key[order], uv_px[order, 1]
    n = len(key)
    active = np.arange(n - 1)
    found = []
    step = 1
    while len(active):  # step k: each point against the k-th next one along u, while any is still within reach
        active = active[active + step < n]
        active = active[key[active + step] - key[active] <= reach_px]
        found.append(active[np.abs(v[active + step] - v[active]) <= reach_px])
        found.append(found[-1] + step)
        step += 1
    i, j = np.concatenate(found[0::2] + [np.zeros(0, np.int64)]), np.concatenate(found[1::2] + [np.zeros(0, np.int64)])
    return order[i], order[j]


def occlusion_keep_mask_batch(uv_px: np.ndarray, depth_m: np.ndarray, group: np.ndarray, radius_px: float = 30.0,
                              depth_margin_m: float = 0.3, mode: str = "nearest") -> np.ndarray:
    """`occlusion_keep_mask` of many keyframes at once: (N,) bool, group (N,) the keyframe of each point.

    Candidate neighbours come from one sort-and-sweep along u over all keyframes side by side (about twice as fast
    as one k-d tree here: radar points are few per image and spread along u); their distances are then computed
    from the pixels themselves, so the side-by-side shift never rounds a verdict. "nearest" looks only at pairs
    within the radius (a nearest neighbour farther away never occludes); an exact tie between equally near
    neighbours counts any of them.
    """
    if mode not in ("nearest", "any", "off"):
        raise ValueError(f"occlusion mode '{mode}' unknown; valid: nearest, any, off")
    n = len(depth_m)
    if mode == "off" or n < 2:
        return np.ones(n, dtype=bool)
    i, j = _candidate_pairs(uv_px, np.asarray(group), radius_px * (1 + 1e-9) + 1e-9)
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
    occluded[src[closer & (dist == nearest[src])]] = True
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
