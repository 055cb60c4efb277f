"""The paper's IoU filter on projected annotation boxes (STAR-Bench-anno), per keyframe and batched."""
from __future__ import annotations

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
