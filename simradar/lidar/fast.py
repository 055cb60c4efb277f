"""Compiled (numba) steps 3-5 of `simradar.lidar.model`: ray casting, returns and motion compensation, ray by
ray and box by box, with no temporary arrays.

Optional: without numba, `AVAILABLE` is False and `model.trace_numpy` runs. Same inputs, same random draws, the
same formulas; the results agree to rounding (sin, cos and powers come from another maths library), which the
tests check. Each path is deterministic on its own.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from simradar.geometry import RigidTransform
from simradar.lidar.config import LidarConfig
from simradar.lidar.model import directions_ego
from simradar.lidar.raycast import Rays, sweep_yaw_drift_rad
from simradar.lidar.returns import SQRT3
from simradar.world import KIND_GROUND, KIND_NO_RETURN

try:
    import numba
except ImportError:  # pragma: no cover - depends on the environment
    numba = None

AVAILABLE = numba is not None
_LN10_OVER_10 = np.log(10.0) / 10.0  # 10 ** (x / 10) = exp(x ln(10) / 10)
# Fast-math without the flags that assume finite numbers (no-hit ranges are inf): approximate library functions,
# contraction into fused multiply-adds, reciprocals.
_FAST = {"afn", "contract", "arcp"}
NEAR_SLACK_M = 1e-3  # taken off the range bound of a box before a ray's nearer hit lets it skip the box


def _slab(o: float, d: float, half: float) -> tuple[float, float]:
    if d == 0.0:
        return (-np.inf, np.inf) if abs(o) <= half else (np.inf, -np.inf)
    t1, t2 = (-half - o) / d, (half - o) / d
    return min(t1, t2), max(t1, t2)


def _to_global(direction_ego, cos_yaw, sin_yaw, k: int, b: int) -> tuple[float, float]:
    """x, y of ray (k, b) in the global frame (as `Rays.direction_global`)."""
    ex, ey = direction_ego[k, b, 0], direction_ego[k, b, 1]
    return cos_yaw[k] * ex - sin_yaw[k] * ey, sin_yaw[k] * ex + cos_yaw[k] * ey


def _cast(origin, direction_ego, cos_yaw, sin_yaw, dt, centre, velocity, yaw, yaw_rate, size_wlh,
          k_first, span, b_lo, n_b, near_m, order, range_m, box, cos_inc):
    """Nearest hit per ray: the ground z = 0 first, then every box over its candidate block (ties: the lowest box
    index, as the numpy reference). Boxes go nearest first (`order`: by `near_m`, a lower bound of every range
    to the box), so a ray that already has a hit nearer than a box skips it, and a firing whose rays all do skips
    the box's pose at that firing."""
    n_fire, n_beam = direction_ego.shape[0], direction_ego.shape[1]
    for k in range(n_fire):
        for b in range(n_beam):
            ez = direction_ego[k, b, 2]  # the yaw turn leaves z alone
            r = k * n_beam + b
            if ez < 0 and origin[k, 2] > 0:
                range_m[r] = -origin[k, 2] / ez
                cos_inc[r] = -ez
    for j in order:
        hx, hy, hz = 0.5 * size_wlh[j, 1], 0.5 * size_wlh[j, 0], 0.5 * size_wlh[j, 2]
        reach_m = near_m[j] - NEAR_SLACK_M
        for q in range(span[j]):
            k = (k_first[j] + q) % n_fire
            open_rays = False
            for b in range(b_lo[j], b_lo[j] + n_b[j]):
                if range_m[k * n_beam + b] >= reach_m:
                    open_rays = True
                    break
            if not open_rays:
                continue
            a = yaw[j] - yaw_rate[j] * dt[k]
            c, s = np.cos(a), np.sin(a)
            rx = origin[k, 0] - centre[j, 0] + velocity[j, 0] * dt[k]
            ry = origin[k, 1] - centre[j, 1] + velocity[j, 1] * dt[k]
            rz = origin[k, 2] - centre[j, 2]
            ox, oy = c * rx + s * ry, -s * rx + c * ry
            for b in range(b_lo[j], b_lo[j] + n_b[j]):
                r = k * n_beam + b
                if range_m[r] < reach_m:
                    continue
                gx, gy = _to_global(direction_ego, cos_yaw, sin_yaw, k, b)
                dx = c * gx + s * gy
                dy = -s * gx + c * gy
                dz = direction_ego[k, b, 2]
                x_lo, x_hi = _slab(ox, dx, hx)
                y_lo, y_hi = _slab(oy, dy, hy)
                z_lo, z_hi = _slab(rz, dz, hz)
                t_near = max(max(x_lo, y_lo), z_lo)
                t_far = min(min(x_hi, y_hi), z_hi)
                nearer = t_near < range_m[r] or (t_near == range_m[r] and box[r] > j)
                if t_near <= t_far and t_near > 0 and nearer:
                    range_m[r] = t_near
                    box[r] = j
                    cos_inc[r] = abs(dx if x_lo == t_near else (dy if y_lo == t_near else dz))


def _finish(origin, direction_ego, cos_yaw, sin_yaw, range_m, box, cos_inc, box_reflectivity, box_kind, box_body,
            echo_ground, ground_reflectivity, min_range_m, max_range_m, usable_range_m, reference_reflectivity,
            incidence_exponent, range_noise_m, intensity_scale, speckle_db, noise, speckle, rotation, translation,
            points, true_range, kind, body):
    """Detection, noise, intensity and compensation into the sensor frame at the sweep timestamp, per ray
    (`echo_ground`: `ground_echo`, so a ground hit needs no power of its own)."""
    n_fire, n_beam = direction_ego.shape[0], direction_ego.shape[1]
    for k in range(n_fire):
        for b in range(n_beam):
            r = k * n_beam + b
            j = box[r]
            rho = box_reflectivity[j] if j >= 0 else ground_reflectivity
            t = range_m[r]
            seen = t >= min_range_m and t <= max_range_m  # the power law only inside the range gate
            echo = 0.0
            if seen and j < 0:
                echo = echo_ground[k, b]
            elif seen:
                echo = np.exp(incidence_exponent * np.log(cos_inc[r])) if cos_inc[r] > 0 else 0.0
            if seen:
                seen = t <= usable_range_m * np.sqrt(rho * echo / reference_reflectivity)
            m = t + range_noise_m * noise[k, b] if seen else 0.0
            gx, gy = _to_global(direction_ego, cos_yaw, sin_yaw, k, b)
            px = origin[k, 0] + m * gx
            py = origin[k, 1] + m * gy
            pz = origin[k, 2] + m * direction_ego[k, b, 2]
            for i in range(3):
                points[r, i] = rotation[i, 0] * px + rotation[i, 1] * py + rotation[i, 2] * pz + translation[i]
            if seen:
                speckle_k = np.exp(speckle_db * SQRT3 * (2.0 * speckle[k, b] - 1.0) * _LN10_OVER_10)
                value = intensity_scale * rho * echo * speckle_k
                points[r, 3] = min(max(np.round(value), 0.0), 255.0)
                true_range[r] = t
                kind[r] = box_kind[j] if j >= 0 else KIND_GROUND
                body[r] = box_body[j] if j >= 0 else -1
            else:
                points[r, 3] = 0.0
                true_range[r] = 0.0
                kind[r] = KIND_NO_RETURN
                body[r] = -1
            points[r, 4] = b


def _wrap(angle_rad: float) -> float:
    return np.pi - (np.pi - angle_rad) % (2 * np.pi)


def _candidates(origin, sweep_s, az0, yaw_drift, tilt, elevation, n_fire, centre, velocity, yaw, yaw_rate,
                size_wlh, max_range_m, k_first, span, b_lo, n_b, near_m):
    """`raycast.candidate_ranges` box by box (the same formulas, in the same order; outputs filled in place), and
    `near_m`: the bound on the horizontal distance from the sensor to the box over the sweep (inf: no block)."""
    step = 2 * np.pi / n_fire
    o0x, o0y, o1x, o1y, o1z = origin[0, 0], origin[0, 1], origin[-1, 0], origin[-1, 1], origin[-1, 2]
    path_m = np.sqrt((o0x - o1x) ** 2 + (o0y - o1y) ** 2)
    for j in range(len(yaw)):
        k_first[j], span[j], b_lo[j], n_b[j], near_m[j] = 0, 0, 0, 0, np.inf
        vx, vy = velocity[j, 0], velocity[j, 1]
        cx, cy = centre[j, 0] - o1x, centre[j, 1] - o1y
        motion_m = (np.sqrt(vx * vx + vy * vy) + 1.0) * sweep_s + path_m
        if np.hypot(cx, cy) - 0.5 * np.hypot(size_wlh[j, 0], size_wlh[j, 1]) - motion_m > max_range_m:
            continue
        hl, hw = 0.5 * size_wlh[j, 1], 0.5 * size_wlh[j, 0]
        c, s = np.cos(yaw[j]), np.sin(yaw[j])
        centre_az = np.arctan2(cy, cx)
        lo, hi = np.inf, -np.inf
        for q in range(4):  # footprint corners at the sweep timestamp (geometry.box_corners' top face)
            lx = hl if q < 2 else -hl
            ly = hw if q == 0 or q == 3 else -hw
            ex, ey = c * lx - s * ly + centre[j, 0], s * lx + c * ly + centre[j, 1]
            for sx, sy in ((ex - vx * sweep_s - o0x, ey - vy * sweep_s - o0y), (ex - o1x, ey - o1y)):
                off = _wrap(np.arctan2(sy, sx) - centre_az)
                lo, hi = min(lo, off), max(hi, off)
        shift = np.sqrt((vx * sweep_s - (o1x - o0x)) ** 2 + (vy * sweep_s - (o1y - o0y)) ** 2)
        spin = abs(yaw_rate[j]) * sweep_s * np.sqrt(hl * hl + hw * hw)
        d_min = np.inf
        for ox, oy, back_s in ((o0x, o0y, sweep_s), (o1x, o1y, 0.0)):
            rx, ry = centre[j, 0] - vx * back_s - ox, centre[j, 1] - vy * back_s - oy
            fx, fy = max(abs(c * rx + s * ry) - hl, 0.0), max(abs(-s * rx + c * ry) - hw, 0.0)
            d_min = min(d_min, np.hypot(fx, fy))
        d_min = d_min - 0.5 * shift - spin
        d_max = np.sqrt(cx * cx + cy * cy) + np.sqrt(hl * hl + hw * hw) + shift + spin
        margin_az = tilt + yaw_drift + 2 * step + np.arcsin(min(max(spin / max(d_min, 1e-3), 0.0), 1.0))
        lo, hi = lo - margin_az, hi + margin_az
        if d_min <= 0.05 or hi - lo >= np.pi:  # the sensor is (nearly) beside or inside: every firing
            lo, hi = -np.pi, np.pi
        k_centre = ((az0 - centre_az) % (2 * np.pi)) / step
        first = int(np.floor(k_centre - hi / step))
        width = min(int(np.floor((hi - lo) / step)) + 2, n_fire)
        z_top = centre[j, 2] + 0.5 * size_wlh[j, 2] - o1z
        z_bot = centre[j, 2] - 0.5 * size_wlh[j, 2] - o1z
        d_lo = max(d_min, 1e-3)
        el_hi = np.arctan2(z_top, d_lo if z_top > 0 else d_max)
        el_lo = np.arctan2(z_bot, d_lo if z_bot < 0 else d_max)
        margin_el = tilt + 1e-3
        beam_lo = np.searchsorted(elevation, el_lo - margin_el, side="left")
        beam_hi = np.searchsorted(elevation, el_hi + margin_el, side="right")
        beams = max(beam_hi - beam_lo, 0) if d_min <= max_range_m else 0
        k_first[j], span[j], b_lo[j], n_b[j] = first % n_fire, width if beams > 0 else 0, beam_lo, beams
        near_m[j] = d_min if beams > 0 else np.inf


if AVAILABLE:
    _wrap = numba.njit(cache=True, inline="always")(_wrap)
    _candidates = numba.njit(cache=True)(_candidates)
    _slab = numba.njit(cache=True, inline="always")(_slab)
    _to_global = numba.njit(cache=True, inline="always")(_to_global)
    _cast = numba.njit(cache=True, fastmath=_FAST)(_cast)
    _finish = numba.njit(cache=True, fastmath=_FAST)(_finish)


def ground_echo(rays: Rays, lidar: LidarConfig) -> np.ndarray:
    """(F, B) cos(incidence)^k of a ground hit of each ray (cos = -direction z), as `returns.detected` computes
    it; 0 for rays that cannot meet the ground. The directions of F firings are the same in every sweep, and so
    is this (cached)."""
    n_fire = rays.shape[0]
    if rays.direction_ego is directions_ego(lidar, n_fire):
        return _ground_echo_cached(lidar, n_fire)
    return _ground_echo_of(rays.direction_ego[..., 2], lidar.incidence_exponent)


@lru_cache(maxsize=16)
def _ground_echo_cached(lidar: LidarConfig, firings: int) -> np.ndarray:
    out = _ground_echo_of(directions_ego(lidar, firings)[..., 2], lidar.incidence_exponent)
    out.setflags(write=False)
    return out


def _ground_echo_of(dz: np.ndarray, exponent: float) -> np.ndarray:
    return np.where(dz < 0, np.abs(dz) ** exponent, 0.0)


def compiled_candidate_ranges(rays: Rays, boxes, max_range_m: float) -> tuple[np.ndarray, ...]:
    """`raycast.candidate_ranges` compiled: (first firing, firings, first beam, beams) per box, int64; then the
    lower bound (m) of every range from the sensor to each box during the sweep (inf: no block)."""
    n = len(boxes)
    out = (*(np.zeros(n, np.int64) for _ in range(4)), np.full(n, np.inf))
    if n == 0:
        return out
    _candidates(np.ascontiguousarray(rays.origin_global_m), float(rays.time_before_end_s[0]),
                float(rays.azimuth_global_rad[0]), sweep_yaw_drift_rad(rays), float(rays.tilt_rad),
                np.ascontiguousarray(rays.elevation_rad, dtype=np.float64), rays.shape[0],
                np.ascontiguousarray(boxes.center_global_m, dtype=np.float64),
                np.ascontiguousarray(boxes.velocity_global_mps, dtype=np.float64),
                np.ascontiguousarray(boxes.yaw_global_rad, dtype=np.float64),
                np.ascontiguousarray(boxes.yaw_rate_radps, dtype=np.float64),
                np.ascontiguousarray(boxes.size_wlh_m, dtype=np.float64), float(max_range_m), *out)
    return out


def trace(rays: Rays, sb, lidar: LidarConfig, noise: np.ndarray, speckle: np.ndarray,
          to_sensor: RigidTransform) -> tuple[np.ndarray, ...]:
    """Compiled `model.trace_numpy`: (points (N, 5) float32, true range (N,), kind (N,) uint8, body (N,) int64)."""
    n_fire, n_beam = rays.shape
    n = n_fire * n_beam
    boxes = sb.boxes
    range_m, box, cos_inc = np.full(n, np.inf), np.full(n, -1, np.int64), np.zeros(n)
    k_first, span, b_lo, n_b, near_m = compiled_candidate_ranges(rays, boxes, lidar.max_range_m)
    order = np.argsort(near_m, kind="stable")
    direction_ego = np.ascontiguousarray(rays.direction_ego)
    _cast(rays.origin_global_m, direction_ego, rays.cos_yaw, rays.sin_yaw, rays.time_before_end_s,
          boxes.center_global_m, boxes.velocity_global_mps, boxes.yaw_global_rad, boxes.yaw_rate_radps,
          boxes.size_wlh_m, k_first, span, b_lo, n_b, near_m, order, range_m, box, cos_inc)
    points, true_range = np.empty((n, 5), np.float32), np.empty(n)
    kind, body = np.empty(n, np.uint8), np.empty(n, np.int64)
    _finish(rays.origin_global_m, direction_ego, rays.cos_yaw, rays.sin_yaw, range_m, box, cos_inc, sb.reflectivity,
            sb.kind, sb.body, ground_echo(rays, lidar), lidar.ground_reflectivity, lidar.min_range_m,
            lidar.max_range_m, lidar.usable_range_m, lidar.reference_reflectivity, lidar.incidence_exponent,
            lidar.range_noise_m, lidar.intensity_scale, lidar.intensity_speckle_db, noise, speckle,
            to_sensor.rotation, to_sensor.translation_m, points, true_range, kind, body)
    return points, true_range, kind, body
