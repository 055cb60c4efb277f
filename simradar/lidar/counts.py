"""Points inside boxes, as the nuScenes `num_lidar_pts` of an annotation: a pure geometric count."""
from __future__ import annotations

import numpy as np

from simradar.world import Boxes


def points_in_boxes(points_global_m: np.ndarray, boxes: Boxes) -> np.ndarray:
    """(N,) number of the (P, 3) global points inside (or on) each oriented box."""
    points = np.asarray(points_global_m, float).reshape(-1, 3)
    counts = np.zeros(len(boxes), dtype=np.int64)
    for i in range(len(boxes)):
        w, l, h = boxes.size_wlh_m[i]
        rel = points - boxes.center_global_m[i]
        near = np.flatnonzero(np.abs(rel[:, 0]) + np.abs(rel[:, 1]) <= 0.5 * (w + l) * np.sqrt(2.0))  # a cheap bound
        c, s = np.cos(boxes.yaw_global_rad[i]), np.sin(boxes.yaw_global_rad[i])
        x = c * rel[near, 0] + s * rel[near, 1]
        y = -s * rel[near, 0] + c * rel[near, 1]
        counts[i] = int(np.count_nonzero((np.abs(x) <= l / 2) & (np.abs(y) <= w / 2) & (np.abs(rel[near, 2]) <= h / 2)))
    return counts
