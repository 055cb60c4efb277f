"""Radar scatterers: corners and face points on the sides of each box's footprint that face the sensor.

A box's footprint (bottom face, global BEV) has four edges; an edge faces the sensor when the sensor lies on its
outer side. Corners next to a facing edge are strong (dihedral) points; faces get points spaced by
max(point spacing, range x azimuth cell), so objects get fewer points with range. Each box keeps at most
ceil(visible perimeter / spacing) points, capped per class: posts and signs give one point, cars a few.
Line targets (guardrails, kerbs, railings, fences: long and continuous, built of segments) give face points only, so
segment joints do not double up as corners.
The box's RCS is shared among its points; face points lose RCS away from normal incidence.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simradar.radar import fast
from simradar.world import Boxes

GUARDRAIL_CATEGORY = "static.guardrail"
LINE_CATEGORIES = frozenset({GUARDRAIL_CATEGORY, "static.kerb", "static.railing", "static.fence"})


@dataclass(frozen=True)
class Scatterers:
    """M scatterer points on a set of boxes at one instant (global frame)."""

    position_global_m: np.ndarray  # (M, 3)
    box_index: np.ndarray  # (M,) int index into the Boxes they were drawn from
    is_corner: np.ndarray  # (M,) bool
    rcs_dbsm: np.ndarray  # (M,) RCS of this point this sweep (share of the box's RCS, aspect, spread)

    def __len__(self) -> int:
        return len(self.box_index)


@dataclass(frozen=True)
class BoxShape:
    """What `box_scatterers` needs of B boxes that does not depend on the sensor: the footprint's edges (global
    BEV) and which boxes are line targets. Static boxes (a scene's scenery) keep theirs (`model.py` caches it)."""

    start: np.ndarray  # (B, 4, 2) edge start corners
    vec: np.ndarray  # (B, 4, 2) edge vectors
    normal: np.ndarray  # (B, 4, 2) outward unit normals
    length: np.ndarray  # (B, 4) edge lengths, m
    linear: np.ndarray  # (B,) bool: a line target (LINE_CATEGORIES)

    def take(self, index: np.ndarray) -> "BoxShape":
        return BoxShape(*(getattr(self, f)[index] for f in self.__dataclass_fields__))


def box_shape(boxes: Boxes) -> BoxShape:
    """The BoxShape of `boxes`. Corners in `box_corners` order FL, FR, RR, RL (clockwise seen from above); edge k
    runs corner k -> k+1."""
    start = boxes.footprint_global_m
    vec = start[:, [1, 2, 3, 0]] - start  # corner k + 1 - corner k
    length = np.linalg.norm(vec, axis=2, keepdims=True)
    normal = np.stack([-vec[..., 1], vec[..., 0]], axis=-1) / np.maximum(length, 1e-9)
    linear = np.array([c in LINE_CATEGORIES for c in boxes.category], dtype=bool)
    return BoxShape(start, vec, normal, np.linalg.norm(vec, axis=2), linear)


def _rank_within_groups(group: np.ndarray, key: np.ndarray, n_groups: int | None = None,
                        use_numba: bool = True) -> np.ndarray:
    """(M,) 0-based rank of each element by ascending `key` among elements of the same `group` (equal keys: by
    position). Compiled (`simradar.radar.fast`, which needs `n_groups` > every group) when numba is installed,
    `use_numba` and `n_groups` given, else by a lexsort (the reference): the same ranks."""
    if use_numba and n_groups is not None and fast.AVAILABLE:
        return fast.rank_within_groups(np.ascontiguousarray(group, np.int64), np.ascontiguousarray(key, float),
                                       int(n_groups))
    order = np.lexsort((key, group))
    g = group[order]
    first = np.concatenate([[0], np.flatnonzero(g[1:] != g[:-1]) + 1])
    starts = np.repeat(first, np.diff(np.append(first, len(g))))
    rank = np.empty(len(group), dtype=int)
    rank[order] = np.arange(len(g)) - starts
    return rank


def box_scatterers(
    boxes: Boxes,
    sensor_position_global_m: np.ndarray,
    point_spacing_m: float,
    azimuth_cell_rad: float,
    max_points_per_box: int | np.ndarray,
    rcs_spread_db: float,
    face_aspect_exponent: float | np.ndarray,
    corner_gain_db: float,
    height_fraction: tuple[float, float],
    rng: np.random.Generator,
    shape: BoxShape | None = None,
) -> Scatterers:
    """Scatterers of every box seen from a sensor at (3,) `sensor_position_global_m`; see the module docstring.

    `max_points_per_box` and `face_aspect_exponent` are one value for all boxes or (B,) arrays, one per box;
    `shape` is `box_shape(boxes)` where the caller has it."""
    n_boxes = len(boxes)
    if n_boxes == 0:
        return Scatterers(np.zeros((0, 3)), np.zeros(0, int), np.zeros(0, bool), np.zeros(0))
    sensor_xy = np.asarray(sensor_position_global_m, dtype=float)[:2]
    shape = box_shape(boxes) if shape is None else shape
    start, vec, normal, length, linear = shape.start, shape.vec, shape.normal, shape.length, shape.linear
    mid = start + 0.5 * vec
    facing = np.einsum("bkd,bkd->bk", sensor_xy - mid, normal) > 0  # (B, 4)
    rng_centre = np.linalg.norm(boxes.center_global_m[:, :2] - sensor_xy, axis=1)
    spacing = np.maximum(point_spacing_m, rng_centre * azimuth_cell_rad)  # (B,)

    # Corners next to a facing edge (edge k ends at corner k+1, edge k-1 ends at corner k).
    corner_ok = (facing | facing[:, [3, 0, 1, 2]]) & ~linear[:, None]
    cb, ck = np.nonzero(corner_ok)
    corner_xy = start[cb, ck]

    # Face points: a jittered point in each of n equal cells of a facing edge.
    n_face = np.where(facing, np.ceil(length / spacing[:, None]).astype(int) - (~linear[:, None]), 0)
    n_face = np.maximum(n_face, 0)
    fb, fk = np.nonzero(n_face)
    counts = n_face[fb, fk]
    eb, ek = np.repeat(fb, counts), np.repeat(fk, counts)
    cell = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    t = (cell + rng.uniform(0.15, 0.85, len(cell))) / np.repeat(counts, counts)
    face_xy = start[eb, ek] + t[:, None] * vec[eb, ek]

    box_index = np.concatenate([cb, eb])
    is_corner = np.concatenate([np.ones(len(cb), bool), np.zeros(len(eb), bool)])
    xy = np.concatenate([corner_xy, face_xy])
    edge_normal = np.concatenate([np.zeros((len(cb), 2)), normal[eb, ek]])

    # Keep per box the nearest corners first, then face points in random order, up to the box's point budget.
    dist = np.linalg.norm(xy - sensor_xy, axis=1)
    key = np.where(is_corner, dist - 1e6, rng.random(len(xy)))
    visible_perimeter = np.where(facing, length, 0.0).sum(axis=1)
    budget = np.clip(np.ceil(visible_perimeter / spacing), 1, max_points_per_box).astype(int)
    keep = _rank_within_groups(box_index, key, n_boxes) < budget[box_index]
    box_index, is_corner, xy = box_index[keep], is_corner[keep], xy[keep]
    edge_normal, dist = edge_normal[keep], dist[keep]

    # Height on the box, RCS share, aspect loss of face points, per-sweep spread.
    centre_z = boxes.center_global_m[box_index, 2]
    height = boxes.size_wlh_m[box_index, 2]
    z = centre_z - 0.5 * height + rng.uniform(height_fraction[0], height_fraction[1], len(xy)) * height
    n_points = np.bincount(box_index, minlength=n_boxes)[box_index]
    cos_inc = np.abs(np.einsum("md,md->m", edge_normal, sensor_xy - xy)) / np.maximum(dist, 1e-9)
    exponent = np.broadcast_to(np.asarray(face_aspect_exponent, dtype=float), (n_boxes,))[box_index]
    aspect_db = np.where(is_corner, corner_gain_db, 10.0 * exponent * np.log10(np.maximum(cos_inc, 1e-3)))
    rcs = boxes.rcs_dbsm[box_index] - 10.0 * np.log10(n_points) + aspect_db + rng.normal(0.0, rcs_spread_db, len(xy))
    return Scatterers(np.column_stack([xy, z]), box_index, is_corner, rcs)
