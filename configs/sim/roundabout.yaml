# Two-lane roundabout (radius 20 m) with four arms; the ego approaches from the south and leaves north.
seed: 4
scenes: 2
scene_seconds: 20.0
rig_file: ../rig/nuscenes.yaml
traffic:
  scenario: roundabout
  speed_limit_mps: 14.0
  vehicles_count: 14
  traffic_speed_mps: [8.0, 12.0]
  parked_count: 3
  parked_ahead_m: [20.0, 90.0]
  stopped_count: 0
  ego:
    initial_speed_mps: 10.0
    speed_schedule: [[0.0, 12.0], [5.0, 8.0], [9.0, 12.0]]
export: {}
