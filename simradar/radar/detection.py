"""Field of view, radar equation, ground multipath and Swerling I detection of the ARS 408 (radar frame, BEV).

SNR_dB = reference_snr_db + zone gain - edge loss + RCS_dBsm - 40 log10(R / reference_range_m) + two-ray ground
factor; a point is seen with Pd = Pfa^(1 / (1 + SNR)) (Swerling I, one look).

The cluster cap (`strongest`): the ARS 408 sends at most `max_detections` clusters per cycle (125 in nuScenes
files). Which ones it keeps is its detection priority, the signal strength: the list is filled from the strongest
peak down, so the weakest clusters are the ones lost. The real sweeps support this rather than a nearest-first rule:
the shared real RADAR_FRONT sweep at the cap still holds clusters out to 220 m, and the clusters of capped sweeps
are mostly strong (median RCS 6 dBsm); a nearest-first cap would empty the far range of every crowded city sweep.
"""
from __future__ import annotations

import numpy as np

from simradar.radar.config import RadarConfig


def range_azimuth(points_radar_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N,) horizontal range in m and (N,) azimuth in rad (0 on boresight, positive to the left) of (N, 3) points."""
    p = np.asarray(points_radar_m, dtype=float)
    return np.hypot(p[:, 0], p[:, 1]), np.arctan2(p[:, 1], p[:, 0])


def beam_gain_db(range_m: np.ndarray, azimuth_rad: np.ndarray, radar: RadarConfig) -> np.ndarray:
    """(N,) best two-way gain in dB over the zones containing each point; -inf outside all zones or below min range."""
    gain = np.full(len(range_m), -np.inf)
    az_deg = np.degrees(np.abs(azimuth_rad))
    for zone in radar.fov_zones:
        inside = (az_deg <= zone.half_angle_deg) & (range_m <= zone.max_range_m)
        g = zone.gain_db - radar.beam_edge_loss_db * (az_deg / zone.half_angle_deg) ** 2
        gain = np.where(inside, np.maximum(gain, g), gain)
    gain[range_m < radar.min_range_m] = -np.inf
    return gain


def beam(range_m: np.ndarray, azimuth_rad: np.ndarray, radar: RadarConfig) -> tuple[np.ndarray, np.ndarray,
                                                                                    np.ndarray]:
    """Main-lobe or side-lobe gain of each point: (N,) gain in dB (-inf where neither), (N,) bool side lobe only,
    (N,) index of the zone that gives the gain (-1 for none). The main lobe is `beam_gain_db`; a side lobe counts
    only where no main lobe does."""
    n = len(range_m)
    best, zone_of = np.full(n, -np.inf), np.full(n, -1)
    side, side_zone = np.full(n, -np.inf), np.full(n, -1)
    az_deg = np.degrees(np.abs(azimuth_rad))
    for k, zone in enumerate(radar.fov_zones):
        in_range = range_m <= zone.max_range_m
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
    """(N,) bool: which points the detector reports this sweep."""
    return rng.random(len(snr_db_values)) < detection_probability(snr_db_values, radar.false_alarm_probability)


def strongest(snr_db_values: np.ndarray, max_detections: int) -> np.ndarray:
    """Indices of at most `max_detections` entries with the highest SNR (ties broken by index), ascending."""
    if len(snr_db_values) <= max_detections:
        return np.arange(len(snr_db_values))
    order = np.lexsort((np.arange(len(snr_db_values)), -np.asarray(snr_db_values)))
    return np.sort(order[:max_detections])
