"""The paper's IoU filter on projected annotation boxes (STAR-Bench-anno): per keyframe in numpy (the reference)
and batched, compiled with numba (tests/pipeline checks both give the same verdicts)."""
from __future__ import annotations

import numba
import numpy as np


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


@numba.njit(cache=True)
def _greedy_groups(boxes_xyxy: np.ndarray, starts: np.ndarray, threshold: float) -> np.ndarray:
    """The greedy rule of `iou_keep_mask` over boxes sorted by group, then near to far; group g is rows
    starts[g]:starts[g + 1]. Same IoU arithmetic as `box_iou` (no fast-math), so the same verdicts."""
    kept = np.zeros(len(boxes_xyxy), dtype=np.bool_)
    for g in range(len(starts) - 1):
        for i in range(starts[g], starts[g + 1]):
            ax0, ay0, ax1, ay1 = boxes_xyxy[i, 0], boxes_xyxy[i, 1], boxes_xyxy[i, 2], boxes_xyxy[i, 3]
            area_i = (ax1 - ax0) * (ay1 - ay0)
            keep = True
            for j in range(starts[g], i):  # nearer boxes of the same group
                if not kept[j]:
                    continue
                w = min(ax1, boxes_xyxy[j, 2]) - max(ax0, boxes_xyxy[j, 0])
                h = min(ay1, boxes_xyxy[j, 3]) - max(ay0, boxes_xyxy[j, 1])
                inter = max(w, 0.0) * max(h, 0.0)
                union = area_i + (boxes_xyxy[j, 2] - boxes_xyxy[j, 0]) * (boxes_xyxy[j, 3] - boxes_xyxy[j, 1]) - inter
                if (inter / union if union > 0 else 0.0) > threshold:
                    keep = False
                    break
            kept[i] = keep
    return kept


def iou_keep_mask_batch(boxes_xyxy: np.ndarray, distance_m: np.ndarray, group: np.ndarray,
                        iou_threshold: float = 0.3) -> np.ndarray:
    """`iou_keep_mask` of many keyframes at once: (M,) bool, group (M,) the keyframe of each box; one compiled
    pass over the boxes sorted by keyframe, then near to far (stable, as the per-keyframe argsort)."""
    keep = np.zeros(len(distance_m), dtype=bool)
    if not len(distance_m):
        return keep
    order = np.lexsort((distance_m, group))
    g = group[order]
    starts = np.flatnonzero(np.r_[True, g[1:] != g[:-1], True])
    keep[order] = _greedy_groups(np.ascontiguousarray(boxes_xyxy[order], dtype=np.float64), starts,
                                 float(iou_threshold))
    return keep
