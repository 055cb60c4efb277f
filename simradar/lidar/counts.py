"""Points inside boxes, as the nuScenes `num_lidar_pts` of an annotation: a pure geometric count."""
from __future__ import annotations

import numpy as np

from simradar.world import Boxes

_BOUND_SLACK_M = 1e-6  # keeps the broad phase a superset of the exact test whatever the rounding


def points_in_boxes(points_global_m: np.ndarray, boxes: Boxes) -> np.ndarray:
    """(N,) number of the (P, 3) global points inside (or on) each oriented box.

    Broad phase: the points sorted by x once; each box tests only the slice within its footprint's circumradius
    in x (and then in y), so the work grows with the points near boxes, not points x boxes."""
    points = np.asarray(points_global_m, float).reshape(-1, 3)
    counts = np.zeros(len(boxes), dtype=np.int64)
    order = np.argsort(points[:, 0])  # any order of equal x: only counts come out
    sorted_points = points[order]
    xs = sorted_points[:, 0]
    for i in range(len(boxes)):
        w, l, h = boxes.size_wlh_m[i]
        centre = boxes.center_global_m[i]
        reach = 0.5 * np.hypot(w, l) + _BOUND_SLACK_M
        lo, hi = np.searchsorted(xs, centre[0] - reach, "left"), np.searchsorted(xs, centre[0] + reach, "right")
        rel = sorted_points[lo:hi] - centre
        rel = rel[np.abs(rel[:, 1]) <= reach]
        c, s = np.cos(boxes.yaw_global_rad[i]), np.sin(boxes.yaw_global_rad[i])
        x = c * rel[:, 0] + s * rel[:, 1]
        y = -s * rel[:, 0] + c * rel[:, 1]
        counts[i] = int(np.count_nonzero((np.abs(x) <= l / 2) & (np.abs(y) <= w / 2) & (np.abs(rel[:, 2]) <= h / 2)))
    return counts
