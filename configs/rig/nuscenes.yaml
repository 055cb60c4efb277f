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
  fov_zones:
  - {half_angle_deg: 9.0, max_range_m: 250.0, gain_db: 0.0}
  - {half_angle_deg: 45.0, max_range_m: 70.0, gain_db: -6.0}
  - {half_angle_deg: 60.0, max_range_m: 20.0, gain_db: -12.0}
  min_range_m: 0.25
  beam_edge_loss_db: 3.0
  reference_snr_db: 5.0
  reference_range_m: 100.0
  false_alarm_probability: 1.0e-06
  max_detections: 125
  vehicle_point_spacing_m: 1.5
  scenery_point_spacing_m: 4.0
  azimuth_cell_deg: 1.6
  max_points_per_vehicle: 6
  max_points_per_scenery: 4
  scatterer_rcs_spread_db: 3.0
  face_aspect_exponent: 2.5
  corner_gain_db: 3.0
  scatterer_height_fraction: [0.2, 0.6]
  underbody_probability: 0.3
  underbody_loss_db: 8.0
  range_noise_m: 0.1
  azimuth_noise_deg: 0.3
  velocity_noise_mps: 0.05
  rcs_noise_db: 1.0
  position_resolution_m: 0.2
  velocity_resolution_mps: 0.25
  rcs_resolution_dbsm: 0.5
  rcs_limits_dbsm: [-64.0, 63.5]
  clutter_rate_per_sweep: 3.0
  clutter_rcs_mean_dbsm: -4.0
  clutter_rcs_std_db: 4.0
  clutter_velocity_std_mps: 0.5
  ghost_probability: 0.15
  ghost_loss_db: 6.0
  ghost_max_guardrail_distance_m: 15.0
  stationary_threshold_mps: 0.5
  crossing_angle_deg: 60.0
  stationary_candidate_probability: 0.25
  stopped_label_probability: 0.5
  dyn_prop_error_rate: 0.03
  real_invalid_rate: 0.02
  real_ambiguous_rate: 0.02
  clutter_invalid_probability: 0.7
  clutter_ambiguous_probability: 0.5
  ghost_invalid_probability: 0.6
  ghost_ambiguous_probability: 0.4

