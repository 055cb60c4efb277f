# Sensor rig matching nuScenes (n015 calibration): CAM_FRONT and RADAR_FRONT on the ego.
# Ego frame: x forward, y left, z up, origin at the rear-axle centre on the ground; metres, degrees, hertz.
camera:
  channel: CAM_FRONT
  width_px: 1600
  height_px: 900
  fx_px: 1266.417
  fy_px: 1266.417
  cx_px: 816.267
  cy_px: 491.507
  translation_ego_m: [1.70, 0.016, 1.51]
  rotation_ego_ypr_deg: [0.0, 0.0, 0.0]  # camera body (x forward, y left, z up): looking straight ahead
  rate_hz: 12.0
  phase_s: 0.0
  render:
    near_plane_m: 0.1
    haze_distance_m: 700.0
    marking_range_m: 200.0
    sun_azimuth_deg: 35.0
    sun_elevation_deg: 50.0
    sun_jitter_deg: 2.0
    ambient: 0.45
    exposure_jitter: 0.04
    colour_jitter: 0.04
    noise_sigma_dn: 2.5
# Continental ARS 408-21 (see simradar/radar/config.py for each parameter's meaning and unit).
radar:
  channel: RADAR_FRONT
  translation_ego_m: [3.412, 0.0, 0.5]
  yaw_deg: 0.2
  rate_hz: 13.0
  phase_s: 0.031
  # Two scans each cycle, each with its own detector and cluster list (detection.py): the far scan (zone 1) and the
  # near scan (zones 2 and 3, one antenna pattern). Zone gains from the data sheet's ranges for one target: far scan
  # 250 m on boresight, near scan 100 m on its boresight (70 m at +-45 deg) and 20 m at +-60 deg, so gain =
  # 40 log10(R_zone / 250 m), plus the edge loss where the range is stated at the edge: near 40 log10(100/250) =
  # -15.9 dB, wide 40 log10(20/250) + 3 = -40.9 dB. The near scan's range gate is 128 m: the two real near lists
  # that reach it both end there (valid clusters out to 128 m at up to 28 deg, 105 m at 49 deg); the data sheet's
  # 70 / 100 / 20 m are detection ranges of a reference target, not the gate. Elevation opening (data sheet): 14 deg
  # far scan, 20 deg near scan (full angles).
  fov_zones:
  - {half_angle_deg: 9.0, max_range_m: 250.0, gain_db: 0.0, range_resolution_m: 1.79, azimuth_resolution_deg: 1.6,
     elevation_half_angle_deg: 7.0, scan: far}
  - {half_angle_deg: 45.0, max_range_m: 128.0, gain_db: -15.9, range_resolution_m: 0.39, azimuth_resolution_deg: 4.5,
     elevation_half_angle_deg: 10.0, scan: near}
  - {half_angle_deg: 60.0, max_range_m: 128.0, gain_db: -40.9, range_resolution_m: 0.39, azimuth_resolution_deg: 12.3,
     elevation_half_angle_deg: 10.0, scan: near}
  scan_order: [near, far]  # the pcd's cluster list: near list first, then far; the 125 cap is filled in this order
  near_far_range_flag_m: 95.0
  min_range_m: 0.25
  resolve_peaks: true  # one cluster per range-azimuth-Doppler cell (the strongest scatterer's)
  doppler_resolution_mps: 0.1
  beam_edge_loss_db: 3.0
  sidelobe_margin_deg: 3.5  # real 0x07 clusters: 9.0-12.2 deg (far scan) and 61.7-64.2 deg (near scan)
  sidelobe_loss_db: 6.0
  ground_reflection_coefficient: 0.4
  wavelength_m: 0.0039
  # From the data sheet's far range: a 10 dBsm car detected with Pd 0.5 at 250 m in the far beam needs SNR 12.8 dB
  # there (Swerling I, Pfa 1e-6), so 12.8 - 10 + 40 log10(250 / 100) = 18.7 dB for 0 dBsm at 100 m.
  reference_snr_db: 18.7
  reference_range_m: 100.0
  false_alarm_probability: 1.0e-06
  max_detections: 125
  vehicle_point_spacing_m: 1.5
  scenery_point_spacing_m: 1.79  # the far scan's range cell: rough surfaces seen at grazing fill one per cell
  azimuth_cell_deg: 1.6
  max_points_per_vehicle: 6
  max_points_per_scenery: 4
  max_points_per_building: 30
  building_aspect_exponent: 0.5
  scatterer_rcs_spread_db: 3.0
  face_aspect_exponent: 2.5
  corner_gain_db: 3.0
  scatterer_height_fraction: [0.2, 0.6]
  # Under-body returns: an effective model (30 % of the hidden points, 8 dB weaker). The physical road-bounce path
  # (underbody_path: ground_bounce, probability 1, loss 0) moves every raw statistic away from the real sweeps:
  # the real sensor has far returns the box world closes (docs/SIM_TO_REAL.md).
  underbody_probability: 0.3
  underbody_loss_db: 8.0
  underbody_path: fixed
  underbody_floor_reflection: 0.5  # |rho| of a vehicle floor (rough metal), used by underbody_path: ground_bounce
  vehicle_ground_clearance_m: 0.2  # passenger cars 0.15-0.2 m: kerb edges are seen under parked cars
  range_noise_m: 0.1
  azimuth_noise_deg: 0.3
  velocity_noise_mps: 0.05
  rcs_noise_db: 1.0
  position_resolution_m: 0.2
  velocity_resolution_mps: 0.25
  rcs_resolution_dbsm: 0.5
  rcs_limits_dbsm: [-64.0, 63.5]
  # False alarms follow from the detector: Pfa 1e-6 x range-azimuth cells (far 250/1.79 x 18/1.6 = 1571, near
  # 128/0.39 x 90/4.5 + 128/0.39 x 120/12.3 = 9766: 11337) = 0.011 per sweep, each scan its share; RCS from the
  # threshold SNR at each range.
  clutter_rate_per_sweep: null
  clutter_rcs_mean_dbsm: null
  clutter_rcs_std_db: 4.0
  clutter_velocity_std_mps: 0.1
  ghost_probability: 0.15
  ghost_loss_db: 6.0
  ghost_max_guardrail_distance_m: 15.0
  stationary_threshold_mps: 0.5
  crossing_angle_deg: 60.0
  stationary_candidate_probability: 0.2
  weak_candidate_probability: 0.5
  stopped_label_probability: 0.1
  dyn_prop_error_rate: 0.01
  low_rcs_threshold_dbsm: 0.0
  child_margin_db: 10.0
  interference_cells: 1.6
  ghost_invalid_probability: 0.1
  # The SNR-referred quality-field parameters below are fits, not physics: refitted for this rig (two scans, data-sheet
  # gains) on the 3 real sweeps' shares of ambig_state, x_rms, y_rms and vx_rms (sum of total variations on urban and
  # highway snapshots, a grid over each pair; scripts/fit_quality_fields.py). The fit lands near the first pass's
  # values where the physics kept them (range scale 9.7 -> 10.0), and at a lower azimuth floor, within the data
  # sheet's accuracy (0.1 deg far, 0.3 deg near on boresight, 1 deg at +-45 deg).
  ambiguity_snr_db: 13.2
  position_rms_floor_m: 0.62
  range_rms_snr_scale: 10.0
  azimuth_rms_floor_deg: 0.36
  azimuth_rms_snr_scale: 1.7
  velocity_rms_floor_mps: 0.29
  velocity_rms_snr_scale_mps: 0.8
  lateral_velocity_rms_code: 3

# Velodyne HDL-32E as nuScenes LIDAR_TOP (see simradar/lidar/config.py for each parameter's meaning and unit).
lidar:
  enabled: true
  channel: LIDAR_TOP
  translation_ego_m: [0.943713, 0.0, 1.84023]
  rotation_ego_wxyz: [0.7077955119163518, -0.006492242056004365, 0.010646214713995808, -0.7063073142877817]
  rate_hz: 20.0
  phase_s: 0.05
  beams: 32
  elevation_min_deg: -30.67
  elevation_max_deg: 10.67
  firing_period_us: 46.08
  rotation_jitter_rel: 0.0008
  start_azimuth_deg: 180.0
  min_range_m: 0.3
  max_range_m: 100.0
  usable_range_m: 70.0
  reference_reflectivity: 0.1
  incidence_exponent: 0.3
  range_noise_m: 0.02
  intensity_scale: 100.0
  ground_reflectivity: 0.1
  vehicle_reflectivity: 0.15
  guardrail_reflectivity: 0.2
  post_reflectivity: 0.2
  sign_reflectivity: 0.9
  building_reflectivity: 0.15
  intensity_speckle_db: 2.0
  ego_roof_center_ego_m: [0.94, 0.0, 0.76]
  ego_roof_size_wlh_m: [1.3, 1.3, 1.52]
