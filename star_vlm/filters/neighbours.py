"""The paper's radar occlusion rule on projected points: filters `paper` (nearest neighbour) and `any`.

For each projected point, its nearest neighbour in image coordinates; if that neighbour is within N px and closer
in depth by more than tau, the point is occluded (paper, STAR-Bench). Variant "any": any neighbour within N that is
closer by more than tau occludes it. Distances are inclusive (<= N). Pure numpy + scipy, no loops per point.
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
