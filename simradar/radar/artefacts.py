"""What makes a radar imperfect: measurement noise and quantisation, false alarms (clutter) and multipath ghosts.

Under-body returns (kind 4) come from `visibility.py`'s hidden points and are chosen in `model.py`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simradar.radar import detection
from simradar.radar.config import RadarConfig


def quantise(values: np.ndarray, step: float) -> np.ndarray:
    """Round to the nearest multiple of `step` (the ARS 408 CAN signal resolution)."""
    return np.round(np.asarray(values, dtype=float) / step) * step


@dataclass(frozen=True)
class Measurement:
    """Noisy, quantised measurements of N detections in the radar frame."""

    x_m: np.ndarray  # (N,) quantised to position_resolution_m
    y_m: np.ndarray  # (N,)
    radial_velocity_mps: np.ndarray  # (N,) noisy relative radial velocity (quantised later, per component)
    rcs_dbsm: np.ndarray  # (N,) noisy, quantised and clipped RCS


def measure(
    points_radar_m: np.ndarray, radial_velocity_mps: np.ndarray, rcs_dbsm: np.ndarray, radar: RadarConfig,
    rng: np.random.Generator,
) -> Measurement:
    """Add range / azimuth / velocity / RCS noise to true values and quantise position and RCS."""
    n = len(points_radar_m)
    p = np.asarray(points_radar_m, dtype=float)
    r = np.hypot(p[:, 0], p[:, 1]) + rng.normal(0.0, radar.range_noise_m, n)
    az = np.arctan2(p[:, 1], p[:, 0]) + rng.normal(0.0, np.radians(radar.azimuth_noise_deg), n)
    r = np.maximum(r, 0.0)
    v = np.asarray(radial_velocity_mps, dtype=float) + rng.normal(0.0, radar.velocity_noise_mps, n)
    lo, hi = radar.rcs_limits_dbsm
    rcs = np.asarray(rcs_dbsm) + rng.normal(0.0, radar.rcs_noise_db, n)
    rcs = np.clip(quantise(rcs, radar.rcs_resolution_dbsm), lo, hi)
    res = radar.position_resolution_m
    return Measurement(quantise(r * np.cos(az), res), quantise(r * np.sin(az), res), v, rcs)


@dataclass(frozen=True)
class Clutter:
    """K false alarms in the radar frame: no surface at their place."""

    position_radar_m: np.ndarray  # (K, 3), z = 0
    radial_velocity_comp_mps: np.ndarray  # (K,) apparent ego-compensated radial velocity
    rcs_dbsm: np.ndarray  # (K,)


def resolution_cells(radar: RadarConfig) -> np.ndarray:
    """(Z,) range x azimuth resolution cells of each field-of-view zone: max range / range resolution times the zone's
    full width / azimuth resolution (the ARS 408-21 data sheet values of the rig)."""
    return np.array([(z.max_range_m / z.range_resolution_m) * (2.0 * z.half_angle_deg / z.azimuth_resolution_deg)
                     for z in radar.fov_zones])


def false_alarm_rate_per_sweep(radar: RadarConfig, scan: str | None = None) -> float:
    """Mean false alarms per sweep (of one scan's list; None: of all): the rig's override, shared among the scans in
    proportion to their cells, else a CFAR detector's Pfa in every range-azimuth cell."""
    cells = resolution_cells(radar)
    share = 1.0 if scan is None else cells[radar.scan_zones(scan)].sum() / cells.sum()
    if radar.clutter_rate_per_sweep is not None:
        return float(radar.clutter_rate_per_sweep) * share
    return float(radar.false_alarm_probability * cells.sum()) * share


def clutter(radar: RadarConfig, rng: np.random.Generator, scan: str | None = None) -> Clutter:
    """A Poisson number of false alarms (`false_alarm_rate_per_sweep`), static-looking, spread uniformly over the
    range-azimuth cells of the scan's zones (`scan` None: of every zone): a CFAR detector has the same false-alarm probability in every cell, and cells
    are polar (range bins x azimuth bins), so false alarms are uniform in range and azimuth, zone by zone in
    proportion to its cell count. A false alarm is noise above the threshold: with noise power 1 the threshold is
    T = -ln(Pfa) (the Swerling I form of `detection.detection_probability`), the excess of exponential noise above it
    is Exp(1), so its power is T + Exp(1) and its apparent SNR (power - 1) sits just above the threshold; the sensor
    reports the RCS that gives that SNR at its range and beam gain (`detection.snr_db` solved for the RCS). A rig
    `clutter_rcs_mean_dbsm` replaces that by normal RCS (mean, `clutter_rcs_std_db`)."""
    k = int(rng.poisson(false_alarm_rate_per_sweep(radar, scan)))
    zones = np.arange(len(radar.fov_zones)) if scan is None else radar.scan_zones(scan)
    half = np.radians([radar.fov_zones[z].half_angle_deg for z in zones])
    rmax = np.array([radar.fov_zones[z].max_range_m for z in zones])
    cells = resolution_cells(radar)[zones]
    zone = rng.choice(len(cells), size=k, p=cells / cells.sum())
    r = rng.uniform(radar.min_range_m, rmax[zone], k)
    az = rng.uniform(-1.0, 1.0, k) * half[zone]
    pos = np.column_stack([r * np.cos(az), r * np.sin(az), np.zeros(k)])
    v = rng.normal(0.0, radar.clutter_velocity_std_mps, k)
    if radar.clutter_rcs_mean_dbsm is not None:
        rcs = rng.normal(radar.clutter_rcs_mean_dbsm, radar.clutter_rcs_std_db, k)
    else:
        snr = 10.0 * np.log10(-np.log(radar.false_alarm_probability) + rng.exponential(1.0, k) - 1.0)
        rcs = snr - detection.snr_db(np.zeros(k), r, detection.beam_gain_db(r, az, radar, scan=scan), radar)
    return Clutter(pos, v, rcs)


def _guardrail_segments(lines: tuple[np.ndarray, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(S, 2) start and (S, 2) end points of every segment of every guardrail polyline (global BEV)."""
    starts = [np.asarray(l, float)[:-1, :2] for l in lines if len(l) >= 2]
    ends = [np.asarray(l, float)[1:, :2] for l in lines if len(l) >= 2]
    if not starts:
        return np.zeros((0, 2)), np.zeros((0, 2))
    return np.concatenate(starts), np.concatenate(ends)


def mirror_across_guardrails(
    points_global_m: np.ndarray,
    vectors_global: tuple[np.ndarray, ...],
    guardrail_lines_global_m: tuple[np.ndarray, ...],
    sensor_position_global_m: np.ndarray,
    max_distance_m: float,
) -> tuple[np.ndarray, tuple[np.ndarray, ...], np.ndarray]:
    """Multipath images of (N, 3) points and of free (N, 3) vectors (velocities) across the nearest guardrail line.

    The mirror is the infinite line through the guardrail segment nearest to each point (global BEV; z kept).
    Returns (N, 3) mirrored points, the mirrored vectors and (N,) bool: a ghost exists (a guardrail within
    `max_distance_m` of the point, with the sensor on the same side as the point).
    """
    p = np.asarray(points_global_m, dtype=float)
    vecs = [np.asarray(v, dtype=float) for v in vectors_global]
    a, b = _guardrail_segments(guardrail_lines_global_m)
    if len(p) == 0 or len(a) == 0:
        return p.copy(), tuple(v.copy() for v in vecs), np.zeros(len(p), dtype=bool)
    ab = b - a  # (S, 2)
    seg_len2 = np.maximum(np.einsum("sd,sd->s", ab, ab), 1e-12)
    ap = p[:, None, :2] - a[None]  # (N, S, 2)
    t = np.clip(np.einsum("nsd,sd->ns", ap, ab) / seg_len2, 0.0, 1.0)
    dist = np.linalg.norm(ap - t[..., None] * ab[None], axis=2)  # (N, S)
    nearest = np.argmin(dist, axis=1)
    a_n, ab_n = a[nearest], ab[nearest]
    normal = np.column_stack([-ab_n[:, 1], ab_n[:, 0]]) / np.sqrt(seg_len2[nearest])[:, None]  # (N, 2)
    side_p = np.einsum("nd,nd->n", p[:, :2] - a_n, normal)
    side_s = np.einsum("nd,nd->n", np.asarray(sensor_position_global_m, float)[:2] - a_n, normal)
    ok = (dist[np.arange(len(p)), nearest] <= max_distance_m) & (side_p * side_s > 0)
    p_m = p.copy()
    p_m[:, :2] -= 2.0 * side_p[:, None] * normal
    mirrored = []
    for v in vecs:
        v_m = v.copy()
        v_m[:, :2] -= 2.0 * np.einsum("nd,nd->n", v[:, :2], normal)[:, None] * normal
        mirrored.append(v_m)
    return p_m, tuple(mirrored), ok
