"""Compiled (numba) radar kernels: the line of sight (`visibility.hidden_by_vehicles`) point by point and vehicle by
vehicle, with no (points x vehicles) temporaries and no pair lists; the resolved peaks (`detection.resolved_peaks`)
pair by pair, with no (N, N) matrices; the scatterers' ranks within their boxes (`scatterers._rank_within_groups`)
without a sort of all of them.

Optional: without numba, `AVAILABLE` is False and visibility.py's numpy path runs, the reference. Same inputs, the
same float64 formulas in the same order (the circle pre-test, the four edge crossings, the heights at entry and
exit; the same cell comparisons), so the same answers, which tests/radar/test_radar_fast.py checks.
"""
from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:  # pragma: no cover - depends on the environment
    numba = None

AVAILABLE = numba is not None


def _hidden(points, own, sx, sy, sz, centre, radius2, footprint, top, bottom, end_margin_m, hidden):
    """hidden (M,) bool, in place: see `visibility.hidden_by_vehicles`. `points` (M, 3) and `centre` (V, 2) global,
    `own` (M,) the point's vehicle or -1, (sx, sy, sz) the sensor; per vehicle `radius2` its circumscribed circle's
    squared radius, `footprint` (V, 4, 2) its bottom corners, `top` and `bottom` (V,) its body's heights."""
    for m in range(points.shape[0]):
        dx, dy = points[m, 0] - sx, points[m, 1] - sy
        length = np.sqrt(dx * dx + dy * dy)
        short = max(length - end_margin_m, 0.0)
        dx, dy = dx * short / max(length, 1e-9), dy * short / max(length, 1e-9)
        dd = max(dx * dx + dy * dy, 1e-18)
        dz = points[m, 2] - sz
        for v in range(centre.shape[0]):
            if v == own[m]:
                continue
            cx, cy = centre[v, 0] - sx, centre[v, 1] - sy
            along = min(max((dx * cx + dy * cy) / dd, 0.0), 1.0)
            gx, gy = cx - along * dx, cy - along * dy
            if not gx * gx + gy * gy <= radius2[v] * (1.0 + 1e-9) + 1e-12:
                continue
            t_in, t_out, crossed = np.inf, -np.inf, False
            for k in range(4):
                k1 = (k + 1) % 4
                ax, ay = footprint[v, k, 0], footprint[v, k, 1]
                ex, ey = footprint[v, k1, 0] - ax, footprint[v, k1, 1] - ay
                qx, qy = ax - sx, ay - sy
                denom = dx * ey - dy * ex
                if not abs(denom) > 1e-12:
                    continue
                t = (qx * ey - qy * ex) / denom
                w = (qx * dy - qy * dx) / denom
                if t >= 0 and t <= 1 and w >= 0 and w <= 1:
                    crossed = True
                    t_in, t_out = min(t_in, t), max(t_out, t)
            if not crossed:
                continue
            z_in, z_out = sz + t_in * dz, sz + t_out * dz
            if min(z_in, z_out) < top[v] and max(z_in, z_out) > bottom[v]:
                hidden[m] = True
                break


def resolved_peaks(range_m, azimuth_rad, radial_velocity_mps, snr_db_values, range_cell_m, azimuth_cell_rad,
                   doppler_cell_mps):
    """`detection.resolved_peaks` compiled, pair by pair with an early exit: (N,) bool, the same comparisons."""
    n = range_m.shape[0]
    peak = np.ones(n, dtype=np.bool_)
    for i in range(n):
        for j in range(n):
            stronger = snr_db_values[j] > snr_db_values[i] or (snr_db_values[j] == snr_db_values[i] and j < i)
            if (stronger and abs(range_m[i] - range_m[j]) < range_cell_m[i]
                    and abs(azimuth_rad[i] - azimuth_rad[j]) < azimuth_cell_rad[i]
                    and abs(radial_velocity_mps[i] - radial_velocity_mps[j]) < doppler_cell_mps):
                peak[i] = False
                break
    return peak


def rank_within_groups(group, key, n_groups):
    """`scatterers._rank_within_groups` compiled: (M,) 0-based rank of each element by ascending `key` among the
    elements of its group (`group` (M,) in 0..n_groups - 1), equal keys by position (lexsort is stable): a stable
    counting sort by group, then within each group the count of elements before it in that order."""
    m = group.shape[0]
    start = np.zeros(n_groups + 1, np.int64)
    for i in range(m):
        start[group[i] + 1] += 1
    for g in range(n_groups):
        start[g + 1] += start[g]
    fill = start[:-1].copy()
    members = np.empty(m, np.int64)
    for i in range(m):
        members[fill[group[i]]] = i
        fill[group[i]] += 1
    rank = np.empty(m, np.int64)
    for g in range(n_groups):
        for a in range(start[g], start[g + 1]):
            i, r = members[a], 0
            for b in range(start[g], start[g + 1]):
                j = members[b]
                if key[j] < key[i] or (key[j] == key[i] and j < i):
                    r += 1
            rank[i] = r
    return rank


if AVAILABLE:
    rank_within_groups = numba.njit(cache=True, nogil=True)(rank_within_groups)
    _hidden = numba.njit(cache=True, nogil=True, error_model="numpy")(_hidden)
    resolved_peaks = numba.njit(cache=True, nogil=True, error_model="numpy")(resolved_peaks)


def hidden_by_vehicles(points_global_m: np.ndarray, own_vehicle_index: np.ndarray, sensor_position_global_m,
                       vehicles, ground_clearance_m: float, end_margin_m: float) -> np.ndarray:
    """`visibility.hidden_by_vehicles` compiled (`end_margin_m`: its `_END_MARGIN_M`); (M,) bool."""
    s = np.asarray(sensor_position_global_m, dtype=float)
    size = np.asarray(vehicles.size_wlh_m, dtype=float)
    centre = np.ascontiguousarray(vehicles.center_global_m, dtype=float)
    top = centre[:, 2] + 0.5 * size[:, 2]
    bottom = top - size[:, 2] + ground_clearance_m
    hidden = np.zeros(len(points_global_m), dtype=bool)
    _hidden(np.ascontiguousarray(points_global_m, dtype=float), np.ascontiguousarray(own_vehicle_index, np.int64),
            float(s[0]), float(s[1]), float(s[2]), np.ascontiguousarray(centre[:, :2]),
            0.25 * (size[:, 0] ** 2 + size[:, 1] ** 2),
            np.ascontiguousarray(vehicles.footprint_global_m, dtype=float), top, bottom,
            float(end_margin_m), hidden)
    return hidden
