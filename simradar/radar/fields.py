"""The 18 nuScenes radar pcd fields (ARS 408 cluster list) from measured detections and their SNR.

Every quality field is a consequence of what the sensor can know about a cluster: its SNR, its RCS, its place in
the beam (main or side lobe), and the clusters it cannot resolve from (closer than one resolution cell of its scan
in both range and azimuth: `FovZone.range_resolution_m`, `azimuth_resolution_deg`). Truth kinds only enter where
the sensor itself can tell (a recognised multipath mirror, with `ghost_invalid_probability`). A neighbour counts
within `interference_cells` cells in both range and azimuth: a windowed FFT peak's main lobe spans +-2 resolution
cells (Hann), so a second peak closer than that shifts or masks it.
- invalid_state, first match: side-lobe cluster 0x07 (outside the field of view); recognised mirror 0x06; an
  unresolved neighbour stronger by more than `child_margin_db` 0x09 (high child probability); an unresolved stronger
  neighbour 0x0b (no local maximum); RCS below `low_rcs_threshold_dbsm` 0x04 (valid, low RCS); a near-scan cluster
  beyond `near_far_range_flag_m` inside the far beam 0x0f (valid cluster above 95 m in near range: real near lists
  flag 8 of their 15 such clusters, and hardly any outside the far beam); unresolved neighbours (of the same
  scan) all weaker 0x10 (high multi-target probability); else 0x00 valid. So crowded scenes (facades, rows of parked cars,
  guardrails) give many flagged clusters and the devkit's default filter (invalid_state 0) keeps isolated, strong ones.
- pdh0 (false-alarm probability class) follows the state: 1 (< 25 %) for valid clean clusters (0x00, 0x0f, 0x10), 3 (75 %)
  for weak or secondary ones (0x04, 0x09, 0x0b), 6 (99.9 %) for invalid ones (0x06, 0x07).
- ambig_state: 0 (invalid) for invalid clusters; else 1 (ambiguous: the staggered-ramp Doppler resolution failed)
  with probability exp(-SNR / ambiguity_snr), SNR linear and at least the detector's threshold; else 3.
- dyn_prop from the measured ego-compensated radial velocity v_c: |v_c| < threshold -> 1 stationary or 3 stationary
  candidate (probability `stationary_candidate_probability` for clean clusters, `weak_candidate_probability` for
  flagged ones: the classification needs a confirmed peak); else 0 moving (v_c > 0, receding) or 2 oncoming. Body
  motion across the line of sight (beyond `crossing_angle_deg`): 6 crossing moving, 5 crossing stationary. Stopped
  (not parked) vehicle points 7 with `stopped_label_probability`; side-lobe clusters 4 unknown; a share
  `dyn_prop_error_rate` of all points another class of 0..3 at random.
- x_rms, y_rms, vx_rms: ARS 408 standard-deviation codes (0: 0.005 .. 30: 10, geometric) of the sensor's own
  estimate: range sigma (scale x range cell) / sqrt(SNR), azimuth sigma sqrt(floor^2 + (scale x azimuth cell)^2 /
  SNR), radial velocity sigma scale / sqrt(SNR) (the Cramer-Rao form: a peak is located to a fraction of its cell
  that shrinks as 1/sqrt(SNR)), with the SNR at least the detector's threshold (a reported cluster passed it),
  projected on x and y over the floors `position_rms_floor_m` and `velocity_rms_floor_mps` (no real x / y code is
  below 19, 0.6 m, no vx code below 16, 0.29 m/s); vx also gets the azimuth error times the radial velocity; vy_rms
  a constant code (lateral velocity is not measured); invalid side-lobe clusters carry code 0 everywhere, as in
  real files.
- (vx, vy): measured relative radial velocity along the line of sight, radial * (x, y) / r, quantised per component
  to velocity_resolution_mps; (vx_comp, vy_comp): the same after adding back the sensor's own radial velocity.
"""
from __future__ import annotations

import numpy as np

from simradar.radar.artefacts import Measurement, quantise
from simradar.radar.config import RadarConfig
from simradar.world import KIND_GHOST

PCD_FIELDS = (
    ("x", "f4"), ("y", "f4"), ("z", "f4"), ("dyn_prop", "i1"), ("id", "i2"), ("rcs", "f4"),
    ("vx", "f4"), ("vy", "f4"), ("vx_comp", "f4"), ("vy_comp", "f4"), ("is_quality_valid", "i1"),
    ("ambig_state", "i1"), ("x_rms", "i1"), ("y_rms", "i1"), ("invalid_state", "i1"), ("pdh0", "i1"),
    ("vx_rms", "i1"), ("vy_rms", "i1"),
)
RADAR_DTYPE = np.dtype([(name, "<" + t) for name, t in PCD_FIELDS])

DYN_MOVING, DYN_STATIONARY, DYN_ONCOMING, DYN_CANDIDATE = 0, 1, 2, 3
DYN_UNKNOWN, DYN_CROSSING_STATIONARY, DYN_CROSSING_MOVING, DYN_STOPPED = 4, 5, 6, 7
VALID, LOW_RCS, MIRROR, OUTSIDE_FOV, CHILD, NO_LOCAL_MAX = 0x00, 0x04, 0x06, 0x07, 0x09, 0x0B
FAR_IN_NEAR, MULTI_TARGET = 0x0F, 0x10
INVALID_STATES = (MIRROR, OUTSIDE_FOV)
_PDH0 = {VALID: 1, MULTI_TARGET: 1, FAR_IN_NEAR: 1, LOW_RCS: 3, CHILD: 3, NO_LOCAL_MAX: 3, MIRROR: 6, OUTSIDE_FOV: 6}
_PDH0_LUT = np.zeros(32, dtype=np.int8)
_PDH0_LUT[list(_PDH0)] = list(_PDH0.values())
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
    invalid_state: np.ndarray | None = None,
) -> np.ndarray:
    """(N,) int8 dynamic property (see the module docstring) of detections with (N, 2) unit lines of sight."""
    n = len(radial_velocity_comp_mps)
    state = np.zeros(n, dtype=int) if invalid_state is None else np.asarray(invalid_state)
    v_c = np.asarray(radial_velocity_comp_mps, dtype=float)
    still = np.abs(v_c) < radar.stationary_threshold_mps
    out = np.where(v_c > 0, DYN_MOVING, DYN_ONCOMING)
    clean = (state == VALID) | (state == MULTI_TARGET)
    p_candidate = np.where(clean, radar.stationary_candidate_probability, radar.weak_candidate_probability)
    out = np.where(still, np.where(rng.random(n) < p_candidate, DYN_CANDIDATE, DYN_STATIONARY), out)
    vel = np.asarray(point_velocity_radar_mps, dtype=float)[:, :2]
    speed = np.linalg.norm(vel, axis=1)
    cos_los = np.abs(np.einsum("nd,nd->n", vel, line_of_sight_radar)) / np.maximum(speed, 1e-9)
    crossing = (speed > radar.stationary_threshold_mps) & (cos_los < np.cos(np.radians(radar.crossing_angle_deg)))
    out = np.where(crossing, np.where(still, DYN_CROSSING_STATIONARY, DYN_CROSSING_MOVING), out)
    out = np.where(np.asarray(stopped) & (rng.random(n) < radar.stopped_label_probability), DYN_STOPPED, out)
    wrong = rng.random(n) < radar.dyn_prop_error_rate
    shift = rng.integers(1, 4, n)  # another class of 0..3
    out = np.where(wrong & (out <= DYN_CANDIDATE), (out + shift) % 4, out)
    out = np.where(state == OUTSIDE_FOV, DYN_UNKNOWN, out)
    return out.astype(np.int8)


def unresolved_neighbours(range_m: np.ndarray, azimuth_rad: np.ndarray, range_cell_m: np.ndarray,
                          azimuth_cell_rad: np.ndarray) -> np.ndarray:
    """(N, N) bool: j lies within one resolution cell of i (|dr| < i's range cell and |daz| < i's azimuth cell),
    j != i. O(N^2) memory: N is at most a few hundred candidate clusters."""
    dr = np.abs(range_m[:, None] - range_m[None, :])
    daz = np.abs(azimuth_rad[:, None] - azimuth_rad[None, :])
    close = (dr < range_cell_m[:, None]) & (daz < azimuth_cell_rad[:, None])
    np.fill_diagonal(close, False)
    return close


def invalid_states(snr_db: np.ndarray, rcs_dbsm: np.ndarray, neighbours: np.ndarray, sidelobe: np.ndarray,
                   recognised_mirror: np.ndarray, radar: RadarConfig, far_in_near: np.ndarray | None = None
                   ) -> np.ndarray:
    """(N,) int8 invalid_state by the first matching rule of the module docstring (`far_in_near`: near-scan
    clusters beyond `near_far_range_flag_m`)."""
    stronger = np.where(neighbours, snr_db[None, :] - snr_db[:, None], -np.inf).max(axis=1, initial=-np.inf)
    state = np.full(len(snr_db), VALID, dtype=np.int8)
    far_in_near = np.zeros(len(snr_db), dtype=bool) if far_in_near is None else np.asarray(far_in_near, bool)
    rules = [  # lowest priority first: later rules overwrite
        (neighbours.any(axis=1), MULTI_TARGET),
        (far_in_near, FAR_IN_NEAR),
        (rcs_dbsm < radar.low_rcs_threshold_dbsm, LOW_RCS),
        (stronger > 0.0, NO_LOCAL_MAX),
        (stronger > radar.child_margin_db, CHILD),
        (recognised_mirror, MIRROR),
        (sidelobe, OUTSIDE_FOV),
    ]
    for mask, code in rules:
        state[mask] = code
    return state


def cfar_threshold_snr(radar: RadarConfig) -> float:
    """Linear SNR at which the Swerling I detector reports half of the targets: 1 + SNR = ln(Pfa) / ln(0.5)."""
    return float(np.log(radar.false_alarm_probability) / np.log(0.5) - 1.0)


def _sigma(floor: float, scale_times_cell: np.ndarray, snr_linear: np.ndarray) -> np.ndarray:
    return np.sqrt(floor**2 + scale_times_cell**2 / np.maximum(snr_linear, 1e-6))


def build_fields(
    measured: Measurement,
    kind: np.ndarray,
    snr_db: np.ndarray,
    sidelobe: np.ndarray,
    zone: np.ndarray,
    sensor_velocity_radar_mps: np.ndarray,
    point_velocity_radar_mps: np.ndarray,
    stopped: np.ndarray,
    radar: RadarConfig,
    rng: np.random.Generator,
) -> np.ndarray:
    """(N,) structured array with RADAR_DTYPE for N measured detections with (N,) mean SNR in dB, (N,) side-lobe
    flag and (N,) index of the FOV zone (scan) that saw them; `kind` only says which are multipath ghosts."""
    n = len(kind)
    out = np.zeros(n, dtype=RADAR_DTYPE)
    x, y = measured.x_m, measured.y_m
    r = np.hypot(x, y)
    az = np.arctan2(y, x)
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
    out["is_quality_valid"] = 1

    zones = radar.fov_zones
    zone = np.clip(np.asarray(zone, int), 0, len(zones) - 1)
    range_cell = np.array([z.range_resolution_m for z in zones])[zone]
    azimuth_cell = np.radians([z.azimuth_resolution_deg for z in zones])[zone]
    snr = np.asarray(snr_db, dtype=float)
    mirror = (kind == KIND_GHOST) & (rng.random(n) < radar.ghost_invalid_probability)
    reach = radar.interference_cells
    scan_names = sorted({z.scan for z in zones})
    scan = np.array([scan_names.index(z.scan) for z in zones])[zone]  # the scan of each cluster, as an integer
    neighbours = unresolved_neighbours(r, az, reach * range_cell, reach * azimuth_cell)
    neighbours &= scan[:, None] == scan[None, :]  # the two scans' lists are detected apart
    far_half_angle = max((z.half_angle_deg for z in zones if z.scan == "far"), default=0.0)
    near = np.array([z.scan == "near" for z in zones])[zone]
    far_in_near = near & (r > radar.near_far_range_flag_m) & (np.degrees(np.abs(az)) <= far_half_angle)
    state = invalid_states(snr, measured.rcs_dbsm, neighbours, np.asarray(sidelobe, bool), mirror, radar, far_in_near)
    out["invalid_state"] = state
    out["pdh0"] = _PDH0_LUT[state]
    invalid = np.zeros(n, dtype=bool)
    for code in INVALID_STATES:  # np.isin costs more than these comparisons on a few hundred clusters
        invalid |= state == code
    measured_snr = np.maximum(10.0 ** (snr / 10.0), cfar_threshold_snr(radar))  # a reported cluster passed it
    ambiguous = rng.random(n) < np.exp(-measured_snr / 10.0 ** (radar.ambiguity_snr_db / 10.0))
    out["ambig_state"] = np.where(invalid, 0, np.where(ambiguous, 1, 3))
    out["dyn_prop"] = dyn_prop(v_comp, los, point_velocity_radar_mps, stopped, radar, rng, state)

    c, s = np.abs(los[:, 0]), np.abs(los[:, 1])
    sr = _sigma(0.0, radar.range_rms_snr_scale * range_cell, measured_snr)
    sa = _sigma(np.radians(radar.azimuth_rms_floor_deg), radar.azimuth_rms_snr_scale * azimuth_cell, measured_snr)
    sv = _sigma(0.0, radar.velocity_rms_snr_scale_mps * np.ones(n), measured_snr)
    floor, v_floor = radar.position_rms_floor_m, radar.velocity_rms_floor_mps
    codes = {
        "x_rms": rms_code(np.sqrt(floor**2 + (c * sr) ** 2 + (r * s * sa) ** 2)),
        "y_rms": rms_code(np.sqrt(floor**2 + (s * sr) ** 2 + (r * c * sa) ** 2)),
        "vx_rms": rms_code(np.sqrt(v_floor**2 + (c * sv) ** 2 + (v_rel * s * sa) ** 2)),
        "vy_rms": np.full(n, radar.lateral_velocity_rms_code, dtype=np.int8),
    }
    for name, code in codes.items():
        out[name] = np.where(state == OUTSIDE_FOV, 0, code)
    return out
