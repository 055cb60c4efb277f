"""Field of view, radar equation and Swerling I detection of the ARS 408 (radar frame, BEV).

SNR_dB = reference_snr_db + zone gain - edge loss + RCS_dBsm - 40 log10(R / reference_range_m); a point is seen
with Pd = Pfa^(1 / (1 + SNR)) (Swerling I, one look); at most `max_detections` survive, the strongest first.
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
