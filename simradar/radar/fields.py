"""The 18 nuScenes radar pcd fields (ARS 408 cluster list) from measured detections.

Value choices, made so that the devkit's default filters (invalid_state == 0, dyn_prop 0..6, ambig_state == 3)
drop mostly artefacts and some stopped cars, as on real data:
- dyn_prop from the measured ego-compensated radial velocity v_c: |v_c| < threshold -> 1 stationary (or 3
  stationary candidate); else 0 moving (v_c > 0, receding) or 2 oncoming (v_c < 0). A point whose body moves
  across the line of sight (beyond `crossing_angle_deg`) is 6 crossing moving, or 5 crossing stationary when its
  v_c is small. Points of stopped (not parked) vehicles are 7 with `stopped_label_probability`. A fraction
  `dyn_prop_error_rate` of all points gets another class at random (wrong labels on parked cars happen).
- invalid_state 0 for real returns except `real_invalid_rate` of them (0x04 valid low RCS if RCS < 0 dBsm, else
  0x10 valid high multi-target probability); clutter 0x01 invalid low RCS (RCS < 0) or 0x0c valid high artefact
  probability with `clutter_invalid_probability`; ghosts 0x06 invalid high mirror probability with
  `ghost_invalid_probability`.
- ambig_state 3 (unambiguous) except `real_ambiguous_rate` of real returns and the clutter / ghost shares: 1.
- pdh0 (false alarm probability class) 1 (< 25%) for real returns, 2..5 for clutter, 3..6 for ghosts.
- x_rms, y_rms, vx_rms, vy_rms: ARS 408 standard-deviation codes (0: 0.005 .. 30: 10, geometric) of the noise model.
- (vx, vy): measured relative radial velocity along the line of sight, radial * (x, y) / r, quantised per component
  to velocity_resolution_mps; (vx_comp, vy_comp): the same after adding back the sensor's own radial velocity.
"""
from __future__ import annotations

import numpy as np

from simradar.radar.artefacts import Measurement, quantise
from simradar.radar.config import RadarConfig
from simradar.world import KIND_CLUTTER, KIND_GHOST

PCD_FIELDS = (
    ("x", "f4"), ("y", "f4"), ("z", "f4"), ("dyn_prop", "i1"), ("id", "i2"), ("rcs", "f4"),
    ("vx", "f4"), ("vy", "f4"), ("vx_comp", "f4"), ("vy_comp", "f4"), ("is_quality_valid", "i1"),
    ("ambig_state", "i1"), ("x_rms", "i1"), ("y_rms", "i1"), ("invalid_state", "i1"), ("pdh0", "i1"),
    ("vx_rms", "i1"), ("vy_rms", "i1"),
)
RADAR_DTYPE = np.dtype([(name, "<" + t) for name, t in PCD_FIELDS])

DYN_MOVING, DYN_STATIONARY, DYN_ONCOMING, DYN_CANDIDATE = 0, 1, 2, 3
DYN_CROSSING_STATIONARY, DYN_CROSSING_MOVING, DYN_STOPPED = 5, 6, 7
_RMS_MIN, _RMS_MAX, _RMS_CODES = 0.005, 10.0, 30


def rms_code(std: np.ndarray) -> np.ndarray:
    """(N,) int8 ARS 408 standard-deviation code of (N,) standard deviations (metres or m/s)."""
    step = np.log(_RMS_MAX / _RMS_MIN) / _RMS_CODES
    code = np.round(np.log(np.maximum(np.asarray(std, float), _RMS_MIN) / _RMS_MIN) / step)
    return np.clip(code, 0, _RMS_CODES).astype(np.int8)


def dyn_prop(
    radial_velocity_comp_mps: np.ndarray,
    line_of_sight_radar: np.ndarray,
    point_velocity_radar_mps: np.ndarray,
    stopped: np.ndarray,
    radar: RadarConfig,
    rng: np.random.Generator,
) -> np.ndarray:
    """(N,) int8 dynamic property (see the module docstring) of detections with (N, 2) unit lines of sight."""
    n = len(radial_velocity_comp_mps)
    v_c = np.asarray(radial_velocity_comp_mps, dtype=float)
    still = np.abs(v_c) < radar.stationary_threshold_mps
    out = np.where(v_c > 0, DYN_MOVING, DYN_ONCOMING)
    out = np.where(still, np.where(rng.random(n) < radar.stationary_candidate_probability, DYN_CANDIDATE,
                                   DYN_STATIONARY), out)
    vel = np.asarray(point_velocity_radar_mps, dtype=float)[:, :2]
    speed = np.linalg.norm(vel, axis=1)
    cos_los = np.abs(np.einsum("nd,nd->n", vel, line_of_sight_radar)) / np.maximum(speed, 1e-9)
    crossing = (speed > radar.stationary_threshold_mps) & (cos_los < np.cos(np.radians(radar.crossing_angle_deg)))
    out = np.where(crossing, np.where(still, DYN_CROSSING_STATIONARY, DYN_CROSSING_MOVING), out)
    out = np.where(np.asarray(stopped) & (rng.random(n) < radar.stopped_label_probability), DYN_STOPPED, out)
    wrong = rng.random(n) < radar.dyn_prop_error_rate
    shift = rng.integers(1, 7, n)  # another class of 0..6
    out = np.where(wrong, (np.minimum(out, 6) + shift) % 7, out)
    return out.astype(np.int8)


def build_fields(
    measured: Measurement,
    kind: np.ndarray,
    sensor_velocity_radar_mps: np.ndarray,
    point_velocity_radar_mps: np.ndarray,
    stopped: np.ndarray,
    radar: RadarConfig,
    rng: np.random.Generator,
) -> np.ndarray:
    """(N,) structured array with RADAR_DTYPE for N measured detections; `kind` (N,) truth kinds set the flags."""
    n = len(kind)
    out = np.zeros(n, dtype=RADAR_DTYPE)
    x, y = measured.x_m, measured.y_m
    r = np.hypot(x, y)
    los = np.column_stack([x, y]) / np.maximum(r, 1e-9)[:, None]
    los[r == 0] = (1.0, 0.0)
    v_rel = measured.radial_velocity_mps
    v_comp = v_rel + los @ np.asarray(sensor_velocity_radar_mps, float)[:2]
    out["x"], out["y"], out["z"] = x, y, 0.0
    out["id"] = np.arange(n)
    out["rcs"] = measured.rcs_dbsm
    out["vx"] = quantise(v_rel * los[:, 0], radar.velocity_resolution_mps)
    out["vy"] = quantise(v_rel * los[:, 1], radar.velocity_resolution_mps)
    out["vx_comp"], out["vy_comp"] = v_comp * los[:, 0], v_comp * los[:, 1]
    out["dyn_prop"] = dyn_prop(v_comp, los, point_velocity_radar_mps, stopped, radar, rng)
    out["is_quality_valid"] = 1

    is_clutter, is_ghost = kind == KIND_CLUTTER, kind == KIND_GHOST
    real = ~(is_clutter | is_ghost)
    low_rcs = measured.rcs_dbsm < 0.0
    u = rng.random((2, n))
    flag_real = real & (u[0] < radar.real_invalid_rate)
    flag_clutter = is_clutter & (u[0] < radar.clutter_invalid_probability)
    invalid = np.zeros(n, dtype=np.int8)
    invalid[flag_real] = np.where(low_rcs, 0x04, 0x10)[flag_real]
    invalid[flag_clutter] = np.where(low_rcs, 0x01, 0x0C)[flag_clutter]
    invalid[is_ghost & (u[0] < radar.ghost_invalid_probability)] = 0x06
    out["invalid_state"] = invalid
    ambiguous = (real & (u[1] < radar.real_ambiguous_rate)) | (is_ghost & (u[1] < radar.ghost_ambiguous_probability))
    ambiguous |= is_clutter & (u[1] < radar.clutter_ambiguous_probability)
    out["ambig_state"] = np.where(ambiguous, 1, 3)
    pdh0 = np.ones(n, dtype=np.int8)
    pdh0[is_clutter] = rng.integers(2, 6, int(is_clutter.sum()))
    pdh0[is_ghost] = rng.integers(3, 7, int(is_ghost.sum()))
    out["pdh0"] = pdh0

    c, s = los[:, 0], los[:, 1]
    sr, sa = radar.range_noise_m, np.radians(radar.azimuth_noise_deg)
    q2 = radar.position_resolution_m**2 / 12.0
    out["x_rms"] = rms_code(np.sqrt((c * sr) ** 2 + (r * s * sa) ** 2 + q2))
    out["y_rms"] = rms_code(np.sqrt((s * sr) ** 2 + (r * c * sa) ** 2 + q2))
    qv2 = radar.velocity_resolution_mps**2 / 12.0
    out["vx_rms"] = rms_code(np.sqrt((c * radar.velocity_noise_mps) ** 2 + qv2))
    out["vy_rms"] = rms_code(np.sqrt((s * radar.velocity_noise_mps) ** 2 + qv2))
    return out
