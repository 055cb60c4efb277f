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
  - {half_angle_deg: 9.0, max_range_m: 250.0, gain_db: 0.0, range_resolution_m: 1.79, azimuth_resolution_deg: 1.6}
  - {half_angle_deg: 45.0, max_range_m: 70.0, gain_db: -6.0, range_resolution_m: 0.39, azimuth_resolution_deg: 4.5}
  - {half_angle_deg: 60.0, max_range_m: 20.0, gain_db: -12.0, range_resolution_m: 0.39, azimuth_resolution_deg: 12.3}
  min_range_m: 0.25
  beam_edge_loss_db: 3.0
  sidelobe_margin_deg: 5.0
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
  underbody_probability: 0.3
  underbody_loss_db: 8.0
  vehicle_ground_clearance_m: 0.2  # passenger cars 0.15-0.2 m: kerb edges are seen under parked cars
  range_noise_m: 0.1
  azimuth_noise_deg: 0.3
  velocity_noise_mps: 0.05
  rcs_noise_db: 1.0
  position_resolution_m: 0.2
  velocity_resolution_mps: 0.25
  rcs_resolution_dbsm: 0.5
  rcs_limits_dbsm: [-64.0, 63.5]
  # False alarms follow from the detector: Pfa 1e-6 x range-azimuth cells (250/1.79 x 18/1.6 + 70/0.39 x 90/4.5
  # + 20/0.39 x 120/12.3 = 1571 + 3590 + 500 = 5661) = 0.0057 per sweep; RCS from the threshold SNR at each range.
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
  # The four SNR-referred fits below were made at reference_snr_db 5.0; the reference rose by 13.7 dB, so they are
  # moved with it (+13.7 dB; scales x 10^(13.7/20) = 4.84) to give the same codes for the same target and range.
  ambiguity_snr_db: 25.7
  position_rms_floor_m: 0.65
  range_rms_snr_scale: 9.7
  azimuth_rms_floor_deg: 0.8
  azimuth_rms_snr_scale: 4.84
  velocity_rms_floor_mps: 0.29
  velocity_rms_snr_scale_mps: 4.84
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
