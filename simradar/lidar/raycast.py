"""Ray casting against the ground plane z = 0 and oriented boxes that move during the sweep (global frame).

Rays are grouped by firing: firing k has one origin and one time; each box is placed at its pose at that time
(constant velocity and yaw rate over the sweep). A box is tested only against the block of firings and beams whose
directions can reach it (a conservative cull from its corners at the first and last firing, its height, the
sweep's motion and the mount tilt), so the work grows with the rays that land near boxes, not with rays x boxes.
`box_hits` is the numpy reference; `simradar.lidar.fast` runs the same blocks compiled.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from simradar.geometry import box_corners
from simradar.world import Boxes

NO_HIT = np.inf


@dataclass(frozen=True)
class Rays:
    """F x B rays, firing-major: unit directions in the ego frame, turned into the global frame by each firing's
    ego yaw (global = Rz(yaw_k) ego)."""

    origin_global_m: np.ndarray  # (F, 3) sensor position at each firing
    direction_ego: np.ndarray  # (F, B, 3) ray directions in the ego frame (the same for every sweep of F firings)
    cos_yaw: np.ndarray  # (F,) cos of the ego yaw at each firing
    sin_yaw: np.ndarray  # (F,)
    time_before_end_s: np.ndarray  # (F,) firing time, seconds before the sweep timestamp
    azimuth_global_rad: np.ndarray  # (F,) horizontal heading of the firing, global frame
    elevation_rad: np.ndarray  # (B,) beam elevations in the sensor frame
    tilt_rad: float  # angle between the sensor's spin axis and global z

    @property
    def shape(self) -> tuple[int, int]:
        return self.direction_ego.shape[:2]

    @cached_property
    def direction_global(self) -> np.ndarray:
        """(F, B, 3) unit ray directions, global frame."""
        d, c, s = self.direction_ego, self.cos_yaw[:, None], self.sin_yaw[:, None]
        return np.stack([c * d[..., 0] - s * d[..., 1], s * d[..., 0] + c * d[..., 1], d[..., 2]], axis=-1)


@dataclass(frozen=True)
class Hits:
    """Nearest hit per ray: range along the ray (inf: none), the box hit (-1: none) and cos(incidence)."""

    range_m: np.ndarray  # (F, B)
    box: np.ndarray  # (F, B) int, index into the boxes, -1 none
    cos_incidence: np.ndarray  # (F, B) |direction . surface normal|


def ground_hits(rays: Rays) -> Hits:
    """Intersections with the ground z = 0 (rays pointing down from above it)."""
    oz = rays.origin_global_m[:, 2][:, None]
    dz = rays.direction_global[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where((dz < 0) & (oz > 0), -oz / dz, NO_HIT)
    return Hits(t, np.full(t.shape, -1), np.abs(dz))


def _wrap(angle_rad: np.ndarray) -> np.ndarray:
    return np.pi - np.mod(np.pi - angle_rad, 2 * np.pi)


def _footprint_distance_m(rel_box: np.ndarray, half_lw: np.ndarray) -> np.ndarray:
    """(N,) horizontal distance from points (box frame, (N, 2)) to rectangles of half-sizes (N, 2); 0 inside."""
    out = np.maximum(np.abs(rel_box) - half_lw, 0.0)
    return np.hypot(out[:, 0], out[:, 1])


def candidate_ranges(rays: Rays, boxes: Boxes, max_range_m: float) -> tuple[np.ndarray, ...]:
    """Per box (first firing, firings, first beam, beams): the block of rays that can meet it (firings wrap
    modulo F), a superset of the true hits; (0 firings) for boxes out of reach.

    Relative to the sensor, each box corner moves on a straight line during the sweep (both bodies at constant
    velocity), so its azimuth changes monotonically: the corners' azimuths at the first and the last firing bound
    the box's azimuth over the whole sweep (yaw rates, the ego's yaw change and the mount tilt add margins).
    """
    out = (np.zeros(len(boxes), np.int64), np.zeros(len(boxes), np.int64), np.zeros(len(boxes), np.int64),
           np.zeros(len(boxes), np.int64))
    # Coarse cull first (most scenery is far): centre distance less the half-diagonal and all motion.
    sweep_s = float(rays.time_before_end_s[0])
    motion_m = (np.linalg.norm(boxes.velocity_global_mps[:, :2], axis=1) + 1.0) * sweep_s + np.linalg.norm(
        rays.origin_global_m[0, :2] - rays.origin_global_m[-1, :2])
    reach = np.hypot(*(boxes.center_global_m[:, :2] - rays.origin_global_m[-1, :2]).T) - 0.5 * np.hypot(
        boxes.size_wlh_m[:, 0], boxes.size_wlh_m[:, 1]) - motion_m <= max_range_m
    near_idx = np.flatnonzero(reach)
    if len(near_idx) == 0:
        return out
    sub = _block_ranges(rays, boxes.center_global_m[near_idx], boxes.size_wlh_m[near_idx],
                        boxes.yaw_global_rad[near_idx], boxes.velocity_global_mps[near_idx],
                        boxes.yaw_rate_radps[near_idx], max_range_m)
    for full, part in zip(out, sub):
        full[near_idx] = part
    return out


def sweep_yaw_drift_rad(rays: Rays) -> float:
    """Largest gap between a firing's global azimuth and the ego-fixed spin (the ego's yaw change over the sweep)."""
    n_fire = rays.shape[0]
    az0, step = rays.azimuth_global_rad[0], 2 * np.pi / n_fire
    return float(np.abs(_wrap(rays.azimuth_global_rad - (az0 - step * np.arange(n_fire)))).max())


def _block_ranges(rays: Rays, center_m: np.ndarray, size_wlh_m: np.ndarray, yaw_rad: np.ndarray,
                  velocity_mps: np.ndarray, yaw_rate_radps: np.ndarray, max_range_m: float) -> tuple[np.ndarray, ...]:
    """`candidate_ranges` of boxes given as arrays (global frame)."""
    n_fire = rays.shape[0]
    step = 2 * np.pi / n_fire
    sweep_s = float(rays.time_before_end_s[0])
    ends = (rays.origin_global_m[0], rays.origin_global_m[-1])  # sensor at the first and the last firing
    corners_end = box_corners(center_m, size_wlh_m, yaw_rad)[:, :4, :2]  # (N, 4, 2) footprint at the sweep timestamp
    corners_start = corners_end - velocity_mps[:, None, :2] * sweep_s
    rel = [corners_start - ends[0][:2], corners_end - ends[1][:2]]
    centre = center_m[:, :2] - ends[1][:2]
    centre_az = np.arctan2(centre[:, 1], centre[:, 0])
    rel_all = np.concatenate(rel, axis=1)  # (N, 8, 2)
    offset = _wrap(np.arctan2(rel_all[..., 1], rel_all[..., 0]) - centre_az[:, None])
    # Footprint distance at both ends (box frame), less what the relative motion can cut in between.
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    half_lw = 0.5 * size_wlh_m[:, [1, 0]]
    shift = np.linalg.norm(velocity_mps[:, :2] * sweep_s - (ends[1][:2] - ends[0][:2]), axis=1)
    spin = np.abs(yaw_rate_radps) * sweep_s * np.linalg.norm(half_lw, axis=1)  # corner travel by yaw rate
    dists = []
    for origin, back_s in ((ends[0], sweep_s), (ends[1], 0.0)):
        r = center_m[:, :2] - velocity_mps[:, :2] * back_s - origin[:2]
        dists.append(_footprint_distance_m(np.stack([c * r[:, 0] + s * r[:, 1], -s * r[:, 0] + c * r[:, 1]], -1),
                                           half_lw))
    d_min = np.minimum(*dists) - 0.5 * shift - spin
    d_max = np.linalg.norm(centre, axis=1) + np.linalg.norm(half_lw, axis=1) + shift + spin
    az0 = rays.azimuth_global_rad[0]
    yaw_drift = sweep_yaw_drift_rad(rays)
    margin_az = rays.tilt_rad + yaw_drift + 2 * step + np.arcsin(np.clip(spin / np.maximum(d_min, 1e-3), 0, 1))
    lo = offset.min(axis=1) - margin_az
    hi = offset.max(axis=1) + margin_az
    surround = (d_min <= 0.05) | (hi - lo >= np.pi)  # the sensor is (nearly) beside or inside: every firing
    lo, hi = np.where(surround, -np.pi, lo), np.where(surround, np.pi, hi)
    # Firing k looks along az0 - k step: azimuth centre_az + off is firing (az0 - centre_az - off) / step.
    k_centre = np.mod(az0 - centre_az, 2 * np.pi) / step
    k_first = np.floor(k_centre - hi / step).astype(int)
    span = np.minimum(np.floor((hi - lo) / step).astype(int) + 2, n_fire)
    # Elevation band of the box seen from anywhere along the sensor's path.
    z_top = center_m[:, 2] + 0.5 * size_wlh_m[:, 2] - ends[1][2]
    z_bot = center_m[:, 2] - 0.5 * size_wlh_m[:, 2] - ends[1][2]
    d_lo = np.maximum(d_min, 1e-3)
    el_hi = np.arctan2(z_top, np.where(z_top > 0, d_lo, d_max))
    el_lo = np.arctan2(z_bot, np.where(z_bot < 0, d_lo, d_max))
    el = rays.elevation_rad
    margin_el = rays.tilt_rad + 1e-3
    b_lo = np.searchsorted(el, el_lo - margin_el, side="left")
    b_hi = np.searchsorted(el, el_hi + margin_el, side="right")  # exclusive
    n_b = np.where(d_min <= max_range_m, np.maximum(b_hi - b_lo, 0), 0)
    return np.mod(k_first, n_fire), np.where(n_b > 0, span, 0), b_lo, n_b


def candidate_pairs(rays: Rays, boxes: Boxes, max_range_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(pair_box, pair_firing, pair_beam): the blocks of `candidate_ranges` as pairs, box-major."""
    n_fire = rays.shape[0]
    if len(boxes) == 0:
        return (np.zeros(0, int),) * 3
    k_first, span, b_lo, n_b = candidate_ranges(rays, boxes, max_range_m)
    counts = span * n_b
    total = int(counts.sum())
    pair_box = np.repeat(np.arange(len(boxes)), counts)
    local = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    nb = n_b[pair_box]
    pair_firing = np.mod(k_first[pair_box] + local // nb, n_fire)
    pair_beam = b_lo[pair_box] + local % nb
    return pair_box, pair_firing, pair_beam


def _slab(o: np.ndarray, d: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Entry and exit parameters of rays o + t d through the slab |x| <= half (1-D arrays); (-inf, inf) for a ray
    parallel to the slab inside it, an empty interval for one parallel outside."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1, t2 = (-half - o) * inv, (half - o) * inv
    parallel = d == 0
    inside = np.abs(o) <= half
    t_lo = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    t_hi = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    return t_lo, t_hi


def _pair_inputs(rays: Rays, boxes: Boxes, pb: np.ndarray, pf: np.ndarray, pbeam: np.ndarray) -> tuple:
    """Per (box, ray) pair: the ray origin relative to the box centre at the firing time (global axes), the ray
    direction, cos / sin of the box yaw at that time and the box half-sizes along its length, width and height."""
    n_beam = rays.shape[1]
    dt = rays.time_before_end_s[pf]
    yaw = boxes.yaw_global_rad[pb] - boxes.yaw_rate_radps[pb] * dt
    vel, centre = boxes.velocity_global_mps[pb], boxes.center_global_m[pb]
    origin = rays.origin_global_m[pf]
    rel = np.stack([origin[:, 0] - centre[:, 0] + vel[:, 0] * dt, origin[:, 1] - centre[:, 1] + vel[:, 1] * dt,
                    origin[:, 2] - centre[:, 2]], axis=-1)
    d = rays.direction_global.reshape(-1, 3)[pf * n_beam + pbeam]
    half = 0.5 * boxes.size_wlh_m[pb][:, [1, 0, 2]]
    return rel, d, np.cos(yaw), np.sin(yaw), half, pf * n_beam + pbeam


def _slab(o: np.ndarray, d: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Entry and exit parameters of rays o + t d through the slab |x| <= half (1-D arrays); (-inf, inf) for a ray
    parallel to the slab inside it, an empty interval for one parallel outside."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (-half - o) / d, (half - o) / d
    parallel = d == 0
    inside = np.abs(o) <= half
    t_lo = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    t_hi = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    return t_lo, t_hi


def pair_hits_numpy(rel, d, c, s, half, ray, n_rays: int) -> Hits:
    """Reference implementation: slab tests of all pairs, then the nearest entry per ray (ties: the first pair)."""
    range_m, box_pair, cos_inc = np.full(n_rays, NO_HIT), np.full(n_rays, -1), np.zeros(n_rays)
    ox, oy, dx, dy = c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1], c * d[:, 0] + s * d[:, 1], \
        -s * d[:, 0] + c * d[:, 1]
    tx, ty, tz = _slab(ox, dx, half[:, 0]), _slab(oy, dy, half[:, 1]), _slab(rel[:, 2], d[:, 2], half[:, 2])
    t_near = np.maximum(np.maximum(tx[0], ty[0]), tz[0])
    t_far = np.minimum(np.minimum(tx[1], ty[1]), tz[1])
    hit = np.flatnonzero((t_near <= t_far) & (t_near > 0))
    t_near = t_near[hit]
    # cos(incidence) = |d . n| with n the normal of the face entered (the slab whose entry is t_near).
    cos_hit = np.abs(np.where(tx[0][hit] == t_near, dx[hit], np.where(ty[0][hit] == t_near, dy[hit], d[hit, 2])))
    ray = ray[hit]
    np.minimum.at(range_m, ray, t_near)
    win = np.flatnonzero(t_near == range_m[ray])[::-1]  # reversed: on ties the first pair is written last
    box_pair[ray[win]] = hit[win]
    cos_inc[ray[win]] = cos_hit[win]
    return Hits(range_m, box_pair, cos_inc)


def box_hits(rays: Rays, boxes: Boxes, max_range_m: float) -> Hits:
    """Nearest entry into any box per ray (slab test in each box's frame at the firing time); ties: first box."""
    shape = rays.shape
    if len(boxes) == 0:
        return Hits(np.full(shape, NO_HIT), np.full(shape, -1), np.zeros(shape))
    pb, pf, pbeam = candidate_pairs(rays, boxes, max_range_m)
    hits = pair_hits_numpy(*_pair_inputs(rays, boxes, pb, pf, pbeam), shape[0] * shape[1])
    box = np.where(hits.box >= 0, pb[np.maximum(hits.box, 0)], -1)
    return Hits(hits.range_m.reshape(shape), box.reshape(shape), hits.cos_incidence.reshape(shape))


def nearest(a: Hits, b: Hits) -> Hits:
    """Per ray, the nearer of two hit sets."""
    take_b = b.range_m < a.range_m
    return Hits(np.where(take_b, b.range_m, a.range_m), np.where(take_b, b.box, a.box),
                np.where(take_b, b.cos_incidence, a.cos_incidence))
