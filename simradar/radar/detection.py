"""Field of view, radar equation, ground multipath and Swerling I detection of the ARS 408 (radar frame, BEV).

SNR_dB = reference_snr_db + zone gain - edge loss + RCS_dBsm - 40 log10(R / reference_range_m) + two-ray ground
factor; a point is seen with Pd = Pfa^(1 / (1 + SNR)) (Swerling I, one look).

Two scans, two cluster lists: the ARS 408 runs a far scan (narrow, long) and a near scan (wide, short) every
cycle, each with its own detector, so a target inside both is detected twice (independent draws, independent
noise). The cluster cap (`capped_lists`): at most `max_detections` clusters per cycle (125 in nuScenes files), the
near list first, then the far list with what is left, each list keeping its strongest clusters. The shared real
pcds show this layout: ids 0..k-1 are near-scan clusters (|azimuth| up to 64 deg, range up to 128 m, sorted by
range), then the far list (|azimuth| <= 12 deg, out to 222 m, sorted by range): 73 + 52, 89 + 36 and 125 + 0
clusters, always 125 in all.
"""
from __future__ import annotations

import numpy as np

from simradar.radar import fast
from simradar.radar.config import RadarConfig


def range_azimuth(points_radar_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N,) horizontal range in m and (N,) azimuth in rad (0 on boresight, positive to the left) of (N, 3) points."""
    p = np.asarray(points_radar_m, dtype=float)
    return np.hypot(p[:, 0], p[:, 1]), np.arctan2(p[:, 1], p[:, 0])


def elevation_rad(points_radar_m: np.ndarray) -> np.ndarray:
    """(N,) elevation in rad above the radar's horizontal boresight plane of (N, 3) radar-frame points."""
    p = np.asarray(points_radar_m, dtype=float)
    return np.arctan2(p[:, 2], np.hypot(p[:, 0], p[:, 1]))


def _in_elevation(zone, elevation: np.ndarray | None) -> np.ndarray | bool:
    return True if elevation is None else np.degrees(np.abs(elevation)) <= zone.elevation_half_angle_deg


def _zones(radar: RadarConfig, scan: str | None):
    """(index, zone) of the zones of `scan` (None: every zone)."""
    return [(k, z) for k, z in enumerate(radar.fov_zones) if scan is None or z.scan == scan]


def beam_gain_db(range_m: np.ndarray, azimuth_rad: np.ndarray, radar: RadarConfig,
                 elevation: np.ndarray | None = None, scan: str | None = None) -> np.ndarray:
    """(N,) best two-way gain in dB over the zones (of `scan`, None: of all scans) containing each point; -inf
    outside them or below min range. `elevation` (N,) rad, None: points on the boresight plane."""
    gain = np.full(len(range_m), -np.inf)
    az_deg = np.degrees(np.abs(azimuth_rad))
    for _, zone in _zones(radar, scan):
        inside = (az_deg <= zone.half_angle_deg) & (range_m <= zone.max_range_m) & _in_elevation(zone, elevation)
        g = zone.gain_db - radar.beam_edge_loss_db * (az_deg / zone.half_angle_deg) ** 2
        gain = np.where(inside, np.maximum(gain, g), gain)
    gain[range_m < radar.min_range_m] = -np.inf
    return gain


def beam(range_m: np.ndarray, azimuth_rad: np.ndarray, radar: RadarConfig, elevation: np.ndarray | None = None,
         scan: str | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Main-lobe or side-lobe gain of each point in the zones of `scan` (None: of all scans): (N,) gain in dB (-inf
    where neither), (N,) bool side lobe only, (N,) index into `fov_zones` of the zone that gives the gain (-1 for
    none). The main lobe is `beam_gain_db`; a side lobe counts only where no main lobe does (azimuth side lobes,
    inside the zone's elevation beam). `elevation` (N,) rad, None: points on the boresight plane."""
    n = len(range_m)
    best, zone_of = np.full(n, -np.inf), np.full(n, -1)
    side, side_zone = np.full(n, -np.inf), np.full(n, -1)
    az_deg = np.degrees(np.abs(azimuth_rad))
    for k, zone in _zones(radar, scan):
        in_range = (range_m <= zone.max_range_m) & _in_elevation(zone, elevation)
        ratio = az_deg / zone.half_angle_deg
        g = zone.gain_db - radar.beam_edge_loss_db * np.minimum(ratio, 1.0) ** 2
        inside = in_range & (ratio <= 1.0) & (g > best)
        best, zone_of = np.where(inside, g, best), np.where(inside, k, zone_of)
        lobe = in_range & (ratio > 1.0) & (az_deg <= zone.half_angle_deg + radar.sidelobe_margin_deg)
        lobe &= g - radar.sidelobe_loss_db > side
        side, side_zone = np.where(lobe, g - radar.sidelobe_loss_db, side), np.where(lobe, k, side_zone)
    near = range_m < radar.min_range_m
    best[near], zone_of[near], side[near] = -np.inf, -1, -np.inf
    sidelobe = ~np.isfinite(best) & np.isfinite(side)
    return np.where(sidelobe, side, best), sidelobe, np.where(sidelobe, side_zone, zone_of)


def ground_multipath_db(range_m: np.ndarray, sensor_height_m: float, point_height_m: np.ndarray,
                        radar: RadarConfig) -> np.ndarray:
    """(N,) two-way two-ray factor 40 log10 |1 - rho exp(j 2 pi dL / lambda)| in dB, dL = 2 h_s h_p / R (the road
    reflection's extra path, flat-earth small-angle form; the minus: phase reversal at grazing incidence); between
    40 log10(1 - rho) and 40 log10(1 + rho)."""
    rho = radar.ground_reflection_coefficient
    if rho == 0.0:
        return np.zeros(len(range_m))
    path = 2.0 * sensor_height_m * np.maximum(np.asarray(point_height_m, float), 0.0) / np.maximum(range_m, 1e-3)
    phase = 2.0 * np.pi * path / radar.wavelength_m
    amplitude = np.abs(1.0 - rho * np.exp(1j * phase))
    return 40.0 * np.log10(amplitude)


def snr_db(rcs_dbsm: np.ndarray, range_m: np.ndarray, gain_db: np.ndarray, radar: RadarConfig) -> np.ndarray:
    """(N,) mean SNR in dB from the radar equation (1/R^4)."""
    r = np.maximum(range_m, 1e-3)
    return radar.reference_snr_db + gain_db + rcs_dbsm - 40.0 * np.log10(r / radar.reference_range_m)


def detection_probability(snr_db_values: np.ndarray, false_alarm_probability: float) -> np.ndarray:
    """(N,) Swerling I single-look Pd = Pfa^(1/(1+SNR)) with SNR linear; 0 where the SNR is -inf."""
    snr = 10.0 ** (np.asarray(snr_db_values, dtype=float) / 10.0)
    return false_alarm_probability ** (1.0 / (1.0 + snr))


def detect(snr_db_values: np.ndarray, radar: RadarConfig, rng: np.random.Generator) -> np.ndarray:
    """(N,) bool: which points the detector reports this sweep (never one outside the beam: SNR -inf)."""
    snr = np.asarray(snr_db_values, dtype=float)
    return (rng.random(len(snr)) < detection_probability(snr, radar.false_alarm_probability)) & np.isfinite(snr)


def strongest(snr_db_values: np.ndarray, max_detections: int) -> np.ndarray:
    """Indices of at most `max_detections` entries with the highest SNR (ties broken by index), ascending."""
    if len(snr_db_values) <= max_detections:
        return np.arange(len(snr_db_values))
    order = np.lexsort((np.arange(len(snr_db_values)), -np.asarray(snr_db_values)))
    return np.sort(order[:max_detections])


def capped_lists(list_index: np.ndarray, snr_db_values: np.ndarray, max_detections: int) -> np.ndarray:
    """Indices kept by the cluster cap over the scans' lists (`list_index` (N,): 0 for the first list of
    `RadarConfig.scan_order`, 1 for the next...): the first list is filled first with its strongest clusters, the
    next ones get what is left of `max_detections`. Ascending."""
    keep, left = [], max_detections
    for k in np.unique(list_index):
        rows = np.flatnonzero(list_index == k)
        chosen = rows[strongest(snr_db_values[rows], left)] if left > 0 else rows[:0]
        keep.append(chosen)
        left -= len(chosen)
    return np.sort(np.concatenate(keep)) if keep else np.zeros(0, dtype=int)


def resolved_peaks(range_m: np.ndarray, azimuth_rad: np.ndarray, radial_velocity_mps: np.ndarray,
                   snr_db_values: np.ndarray, range_cell_m: np.ndarray, azimuth_cell_rad: np.ndarray,
                   doppler_cell_mps: float, use_numba: bool = True) -> np.ndarray:
    """(N,) bool: the detection is a peak of its own, i.e. no stronger detection lies within one resolution cell
    of it in range, azimuth and radial velocity at once (its own scan's cells, (N,) arrays). Scatterers that share
    a range-Doppler-azimuth cell give one peak, so one cluster: the strongest's (ties broken by index). Compiled
    (`simradar.radar.fast`) when numba is installed and `use_numba`, else in numpy (the reference): the same."""
    n = len(range_m)
    if n < 2:
        return np.ones(n, dtype=bool)
    if use_numba and fast.AVAILABLE:
        f64 = lambda a: np.ascontiguousarray(a, dtype=float)  # noqa: E731
        return fast.resolved_peaks(f64(range_m), f64(azimuth_rad), f64(radial_velocity_mps), f64(snr_db_values),
                                   f64(range_cell_m), f64(azimuth_cell_rad), float(doppler_cell_mps))
    same = (np.abs(range_m[:, None] - range_m[None, :]) < range_cell_m[:, None])
    same &= np.abs(azimuth_rad[:, None] - azimuth_rad[None, :]) < azimuth_cell_rad[:, None]
    same &= np.abs(radial_velocity_mps[:, None] - radial_velocity_mps[None, :]) < doppler_cell_mps
    idx = np.arange(n)
    stronger = (snr_db_values[None, :] > snr_db_values[:, None]) | (
        (snr_db_values[None, :] == snr_db_values[:, None]) & (idx[None, :] < idx[:, None]))
    return ~(same & stronger).any(axis=1)
