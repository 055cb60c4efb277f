# STAR-Bench pipeline defaults (star-vlm bench). Every key is validated by star_vlm.config.BenchConfig.
radar:
  channel: RADAR_FRONT
  filter: default        # default (devkit: invalid_state 0, dyn_prop 0..6, ambig_state 3) | all | moving (dyn_prop 0, 2, 6)
  sweeps: 1              # keyframe sweep + (sweeps - 1) earlier ones, each projected with its own ego pose
projection:
  camera_channel: CAM_FRONT
  min_depth_m: 1.0       # devkit map_pointcloud_to_image
  border_px: 1.0         # devkit keeps 1 < u < W - 1, 1 < v < H - 1
filter:                  # radar occlusion filter (docs/FILTERS.md); name selects, each filter reads its own section
  name: paper            # paper | any | none (= off) | lidar_neighbours | lidar_depth | boxes | doppler | combined
                         # | lidar_surface (recommended where the sample has LIDAR_TOP, docs/FILTERS.md)
  paper:                 # paper: nearest neighbour in image coordinates
    radius_px: 30.0      # N, original image pixels
    depth_margin_m: 0.3  # tau
  any:                   # any neighbour within N closer by tau
    radius_px: 30.0
    depth_margin_m: 0.3
  lidar_neighbours:      # Lin et al. IROS 2020
    neighbours: 3
    radius_near_px: 14.0
    radius_far_px: 4.0
    tolerance_near_m: 5.0
    tolerance_far_m: 16.0
    range_far_m: 100.0
    agree_fraction: 0.5
    sweeps: 1
  lidar_depth:           # z-test against (accumulated) lidar depth, ground removed
    sweeps: 1            # > 1: accumulate earlier sweeps (RC-PDA style); measured no better here (docs/FILTERS.md)
    move_with_boxes: false
    window_px: 8.0
    depth_margin_m: 4.0
    min_lidar_points: 2
  boxes:                 # ray from the camera enters an annotated box the point is not on
    depth_margin_m: 2.0
    on_box_margin_m: 0.5
  doppler:               # compensated radial velocity matches neither a box nor static scenery
    velocity_tolerance_mps: 0.5
    box_margin_m: 1.0
  combined:              # boxes (not for rcs >= strong_return_rcs_dbsm) AND doppler AND lidar_depth (docs/FILTERS.md)
    strong_return_rcs_dbsm: 10.0   # null: boxes judge every point
    use_lidar: auto      # auto: where the sample has LIDAR_TOP | always | never
  lidar_surface:         # surface at the point (lidar or box) seen by the camera over the occluders, doppler, boxes
    bev_radius_m: 0.4    # ground-plane radius for lidar surface points: 0.4 m + 0.02 m per m of range, up to 1.5 m
    bev_radius_per_m: 0.02
    bev_radius_max_m: 1.5
    min_surface_points: 1
    keep_beyond_lidar: false       # true: beyond the lidar's reach on its bearing the radar, boxes and horizon decide
    beyond_bearing_deg: 1.0
    beyond_margin_m: 2.0
    visible_fraction: 0.0          # that share of the surface must pass the lidar z-buffer of the camera (0: off)
    cell_px: 4.0
    window_cells: [3, 9]
    depth_margin_m: 0.5
    depth_margin_rel: 0.02
    history_sweeps: 12             # earlier radar sweeps searched for the same static point
    persistence_radius_m: 0.3      # + 0.01 m per m of range
    persistence_radius_per_m: 0.01
    min_persistent_sweeps: 0       # 0: no persistence test; 3 where the radar has false alarms (docs/FILTERS.md)
    seen_fraction: 0.5             # share of the point's surface heights the camera sees over the occluders on its ray
    max_time_offset_s: 0.04        # a point on a moving box, moved this long with it, must stay in the image
    shadow_bearing_deg: 0.2        # occluders of a ray: lidar points in its bearing bin and the two beside it
    lidar_ring_spacing_deg: 1.33   # HDL-32E: 32 rings over 41.3 deg; an occluder may reach one ring over its lidar
    shadow_margin_m: 2.0
    shadow_reach_m: 80.0
    doppler:
      velocity_tolerance_mps: 0.5
      box_margin_m: 1.0
    boxes:
      depth_margin_m: 2.0
      on_box_margin_m: 0.5
anno:
  category_prefixes: [vehicle., human.pedestrian.]
  iou_threshold: 0.3     # paper
  query_height_m: 0.3    # query point: box centre moved to 0.3 m above the box bottom (paper)
  moving_speed_threshold_mps: 0.5   # only where no attribute names the motion state
ego:
  source: auto           # CAN bus expansion when present, else ego-pose finite differences | poses | can_bus
frames:
  count: 3               # K frames ending at the keyframe (temporal input)
  stride: 2              # camera sample_data steps between frames (12 Hz camera: 167 ms)
  at_scene_start: skip   # skip | repeat (repeat the oldest frame available)
image:
  f_norm_px: 1000.0      # focal-length unification (DepthLM)
  jpeg_quality: 95
marker:
  length_px: 40
  head_px: 14
  thickness_px: 3
  color_rgb: [255, 0, 0]
prompt:
  pixel_reference: arrow_and_coords   # arrow_and_coords (paper) | arrow | coords
  tasks: [motion, radial_velocity, ego_velocity]
  sources: [radar, anno]
split:
  mode: auto             # auto: nuscenes rule for v1.0-mini / v1.0-trainval, else by_scene
  seed: 0
  eval_fraction: 0.2
perturbation:            # deliberate radar calibration errors for stress sweeps; zero = the dataset's calibration
  radar_yaw_error_deg: 0.0
  radar_translation_error_m: [0.0, 0.0, 0.0]   # ego frame
  radar_time_offset_ms: 0.0                    # the pipeline takes each sweep as captured this much later
