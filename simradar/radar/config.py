"""Radar rig parameters (nuScenes RADAR_FRONT, Continental ARS 408-21, by default).

Every number of the analytic radar model lives here, with its unit in the name; impossible values (negative
rates, fields of view wider than 180 deg, probabilities outside [0, 1]) are rejected at load.
"""
from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
import pydantic

from simradar.geometry import RigidTransform, rotation_z
from typedyaml import StrictModel

Probability = Annotated[float, pydantic.Field(ge=0.0, le=1.0)]


class FovZone(StrictModel):
    """One field-of-view zone: |azimuth| <= half_angle_deg, |elevation| <= elevation_half_angle_deg and
    range <= max_range_m, with its antenna gain (radar frame; elevation from the horizontal boresight plane)."""

    half_angle_deg: float = pydantic.Field(gt=0, le=90)  # half of the zone's FOV; a full FOV is <= 180 deg
    max_range_m: float = pydantic.Field(gt=0)
    gain_db: float = 0.0  # two-way antenna gain of this beam relative to `RadarConfig.reference_snr_db`
    elevation_half_angle_deg: float = pydantic.Field(90.0, gt=0, le=90)  # 90: no elevation limit
    # The scan this zone belongs to: the ARS 408 runs a far and a near scan every cycle, each with its own detector
    # and cluster list, so a target inside both is reported twice (see `RadarConfig.scan_order`).
    scan: Literal["far", "near"] = "far"
    # Resolution cell of the scan behind this zone (ARS 408-21 data sheet: far scan 1.79 m / 1.6 deg, near scan
    # 0.39 m / 4.5 deg at +-45 deg, 12.3 deg at +-60 deg): two clusters closer than one cell in both are not resolved.
    range_resolution_m: float = pydantic.Field(1.79, gt=0)
    azimuth_resolution_deg: float = pydantic.Field(1.6, gt=0)


class RadarConfig(StrictModel):
    """A 2D automotive radar on the ego. Frame: x forward (boresight), y left, z up; detections have z = 0."""

    channel: str = "RADAR_FRONT"
    translation_ego_m: tuple[float, float, float] = (3.412, 0.0, 0.5)
    yaw_deg: float = 0.2
    rate_hz: float = pydantic.Field(13.0, gt=0)
    phase_s: float = pydantic.Field(0.031, ge=0)  # first sweep time after the scene start, independent of the camera

    # Field of view (ARS 408-21: far beam +-9 deg to 250 m, near beam +-45 deg to 70 m and +-60 deg to 20 m).
    fov_zones: tuple[FovZone, ...] = (
        FovZone(half_angle_deg=9.0, max_range_m=250.0, gain_db=0.0, range_resolution_m=1.79,
                azimuth_resolution_deg=1.6),
        FovZone(half_angle_deg=45.0, max_range_m=70.0, gain_db=-6.0, range_resolution_m=0.39,
                azimuth_resolution_deg=4.5, scan="near"),
        FovZone(half_angle_deg=60.0, max_range_m=20.0, gain_db=-12.0, range_resolution_m=0.39,
                azimuth_resolution_deg=12.3, scan="near"),
    )
    # The cluster list: the scans' lists one after the other in this order, each sorted by range, the cap filled
    # in this order (real nuScenes pcds: ids 0..k-1 the near list, then the far list; 73 + 52, 89 + 36, 125 + 0).
    scan_order: tuple[Literal["far", "near"], ...] = ("near", "far")
    near_far_range_flag_m: float = pydantic.Field(95.0, gt=0)  # near-scan clusters beyond, in the far beam: 0x0f
    min_range_m: float = pydantic.Field(0.25, ge=0)
    # Scatterers within one range, azimuth and Doppler cell of a stronger one are not a cluster of their own
    # (ARS 408-21 velocity resolution 0.37 km/h far, 0.43 km/h near: 0.1 m/s).
    resolve_peaks: bool = False
    doppler_resolution_mps: float = pydantic.Field(0.1, gt=0)
    beam_edge_loss_db: float = pydantic.Field(3.0, ge=0)  # extra loss at a zone's edge, quadratic in az/half_angle
    # Side lobes: a point up to this far outside a zone's azimuth edge (within its range) is still seen, with
    # `sidelobe_loss_db` less gain; the sensor flags such clusters invalid (0x07, outside the field of view).
    sidelobe_margin_deg: float = pydantic.Field(5.0, ge=0)
    sidelobe_loss_db: float = pydantic.Field(6.0, ge=0)
    # Ground multipath: the direct ray and its reflection off the road (two-ray model) interfere; the two-way
    # power factor |1 + rho exp(j 2 pi dL / lambda)|^4 with path difference dL = 2 h_sensor h_point / R.
    ground_reflection_coefficient: Probability = 0.4  # |rho| of asphalt at grazing incidence
    wavelength_m: float = pydantic.Field(0.0039, gt=0)  # 77 GHz

    # Radar equation and detection (Swerling I): SNR = reference_snr_db + gain + rcs - 40 log10(R / R_ref).
    reference_snr_db: float = 5.0  # SNR of a 0 dBsm point at reference_range_m on boresight
    reference_range_m: float = pydantic.Field(100.0, gt=0)
    false_alarm_probability: float = pydantic.Field(1e-6, gt=0, lt=1)  # Pfa of the detector; Pd = Pfa^(1/(1+SNR))
    max_detections: int = pydantic.Field(125, gt=0)  # ARS 408 cluster list length; the strongest are kept

    # Scatterers: corners and points along the sensor-facing faces of every box's footprint.
    vehicle_point_spacing_m: float = pydantic.Field(1.5, gt=0)  # spacing of face points on vehicles at short range
    scenery_point_spacing_m: float = pydantic.Field(4.0, gt=0)  # spacing of face points on guardrails, signs, posts
    azimuth_cell_deg: float = pydantic.Field(1.6, gt=0)  # angular cell: face points get sparser with range
    max_points_per_vehicle: int = pydantic.Field(6, gt=0)
    max_points_per_scenery: int = pydantic.Field(4, gt=0)
    max_points_per_building: int = pydantic.Field(30, gt=0)  # scenery of category 'static.building' (facades)
    # Facades and kerbs are rough (windows, frames, doors; a kerb's chipped edge and stone joints): a weaker aspect
    # loss (model.ROUGH_CATEGORIES).
    building_aspect_exponent: float = pydantic.Field(0.5, ge=0)
    scatterer_rcs_spread_db: float = pydantic.Field(3.0, ge=0)  # per-point, per-sweep log-normal RCS spread
    face_aspect_exponent: float = pydantic.Field(2.5, ge=0)  # face points lose 10*k*log10|cos(incidence)| dB
    corner_gain_db: float = 3.0  # corners are dihedral reflectors: stronger than face points
    scatterer_height_fraction: tuple[Probability, Probability] = (0.2, 0.6)  # z range of points, fraction of height

    # Occlusion and under-body returns: `underbody_probability` of the points hidden by a vehicle come back under it,
    # `underbody_loss_db` weaker. `underbody_path` "fixed": that is all (an effective model standing in for paths the
    # box world lacks, nearer the real cluster counts than the physical path; docs/SIM_TO_REAL.md); "ground_bounce":
    # each also loses what its path costs, the road bounce and the guided bounces under the blockers
    # (visibility.underbody_path_loss_db, with the road's `ground_reflection_coefficient` and the floor's
    # `underbody_floor_reflection`), and skips the two-ray factor.
    underbody_probability: Probability = 0.3
    underbody_loss_db: float = pydantic.Field(8.0, ge=0)
    underbody_path: Literal["fixed", "ground_bounce"] = "fixed"
    underbody_floor_reflection: float = pydantic.Field(0.5, gt=0, le=1)  # |rho| of a vehicle floor (rough metal)
    vehicle_ground_clearance_m: float = pydantic.Field(0.2, ge=0)  # rays this low pass under a vehicle's body

    # Measurement noise (1 sigma) and quantisation of the ARS 408 cluster list.
    range_noise_m: float = pydantic.Field(0.1, ge=0)
    azimuth_noise_deg: float = pydantic.Field(0.3, ge=0)
    velocity_noise_mps: float = pydantic.Field(0.05, ge=0)
    rcs_noise_db: float = pydantic.Field(1.0, ge=0)
    position_resolution_m: float = pydantic.Field(0.2, gt=0)  # of x and y (DistLong, DistLat)
    velocity_resolution_mps: float = pydantic.Field(0.25, gt=0)  # of vx and vy (VrelLong, VrelLat)
    rcs_resolution_dbsm: float = pydantic.Field(0.5, gt=0)
    rcs_limits_dbsm: tuple[float, float] = (-64.0, 63.5)

    # Clutter (kind 2): CFAR false alarms, returns without a body. None (the default) derives them from the detector:
    # a Poisson count with mean false_alarm_probability x the range-azimuth cells of all zones
    # (artefacts.false_alarm_rate_per_sweep), each at the threshold power -ln(Pfa) plus the Exp(1) excess of noise
    # above it, its RCS from the radar equation at its range (artefacts.clutter). Numbers override both (trials).
    clutter_rate_per_sweep: float | None = pydantic.Field(None, ge=0)
    clutter_rcs_mean_dbsm: float | None = None
    clutter_rcs_std_db: float = pydantic.Field(4.0, ge=0)
    clutter_velocity_std_mps: float = pydantic.Field(0.1, ge=0)  # of its apparent ego-compensated radial velocity

    # Multipath ghosts (kind 3): a vehicle detection mirrored across the nearest guardrail or building facade.
    ghost_probability: Probability = 0.15
    ghost_loss_db: float = pydantic.Field(6.0, ge=0)
    ghost_max_guardrail_distance_m: float = pydantic.Field(15.0, gt=0)  # farther mirrors (rail, wall) make no ghost

    # ARS 408 dynamic property and quality fields (see simradar/radar/fields.py for the models).
    stationary_threshold_mps: float = pydantic.Field(0.5, gt=0)  # |compensated radial| below: stationary
    crossing_angle_deg: float = pydantic.Field(60.0, gt=0, lt=90)  # body motion this far off the line of sight
    stationary_candidate_probability: Probability = 0.2  # a clean stationary cluster reported as 3 instead of 1
    weak_candidate_probability: Probability = 0.5  # the same for a flagged (weak, child, unresolved) cluster
    stopped_label_probability: Probability = 0.1  # a stopped (not parked) vehicle point reported as 7
    dyn_prop_error_rate: Probability = 0.01  # any point given a wrong class
    low_rcs_threshold_dbsm: float = 0.0  # below: 0x04 valid cluster with low RCS
    child_margin_db: float = pydantic.Field(10.0, ge=0)  # an unresolved neighbour this much stronger: 0x09 child
    interference_cells: float = pydantic.Field(1.6, gt=0)  # neighbours within this many resolution cells interfere
    ghost_invalid_probability: Probability = 0.1  # a multipath ghost recognised as such (0x06 mirror)
    ambiguity_snr_db: float = 12.0  # P(Doppler ambiguity unresolved, ambig_state 1) = exp(-SNR / this), linear
    # Reported standard deviations (the *_rms codes, fields.py): (scale x cell) / sqrt(SNR), the Cramer-Rao form,
    # over floors; cell: the zone's range / azimuth resolution (unitless scales), velocity: the scale in m/s.
    position_rms_floor_m: float = pydantic.Field(0.65, gt=0)  # of x and y
    range_rms_snr_scale: float = pydantic.Field(2.0, ge=0)
    azimuth_rms_floor_deg: float = pydantic.Field(0.8, gt=0)
    azimuth_rms_snr_scale: float = pydantic.Field(1.0, ge=0)
    velocity_rms_floor_mps: float = pydantic.Field(0.29, gt=0)
    velocity_rms_snr_scale_mps: float = pydantic.Field(1.0, ge=0)
    lateral_velocity_rms_code: int = pydantic.Field(3, ge=0, le=31)  # VrelLat is not measured: a constant code

    @pydantic.field_validator("fov_zones")
    @classmethod
    def _at_least_one_zone(cls, zones: tuple[FovZone, ...]) -> tuple[FovZone, ...]:
        if not zones:
            raise ValueError("at least one field-of-view zone is needed")
        return zones

    @pydantic.model_validator(mode="after")
    def _cross_checks(self) -> "RadarConfig":
        lo, hi = self.scatterer_height_fraction
        if lo > hi:
            raise ValueError(f"scatterer_height_fraction must be (low, high) with low <= high, got {lo, hi}")
        if self.rcs_limits_dbsm[0] >= self.rcs_limits_dbsm[1]:
            raise ValueError(f"rcs_limits_dbsm must be (low, high) with low < high, got {self.rcs_limits_dbsm}")
        if self.min_range_m >= self.max_range_m:
            raise ValueError(f"min_range_m {self.min_range_m} must be below the largest zone range {self.max_range_m}")
        scans = {z.scan for z in self.fov_zones}
        if len(set(self.scan_order)) != len(self.scan_order) or not scans <= set(self.scan_order):
            raise ValueError(f"scan_order {list(self.scan_order)} must name each scan of fov_zones ({sorted(scans)}) "
                             "once")
        return self

    def scan_zones(self, scan: str) -> np.ndarray:
        """Indices into `fov_zones` of the zones of one scan."""
        return np.array([k for k, z in enumerate(self.fov_zones) if z.scan == scan], dtype=int)

    @property
    def max_range_m(self) -> float:
        """The largest range of any zone."""
        return max(z.max_range_m for z in self.fov_zones)

    @property
    def extrinsic(self) -> RigidTransform:
        """radar -> ego."""
        return RigidTransform(rotation_z(np.radians(self.yaw_deg)), np.asarray(self.translation_ego_m, float))
