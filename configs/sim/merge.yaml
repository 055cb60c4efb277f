# Two-lane highway with an on-ramp joining from the right 200-380 m ahead of the ego start.
seed: 3
scenes: 2
scene_seconds: 20.0
rig_file: ../rig/nuscenes.yaml
traffic:
  scenario: merge
  lanes_count: 2
  vehicles_count: 24
  density_veh_per_km_lane: 16.0
  traffic_speed_mps: [18.0, 28.0]
  parked_count: 3
  parked_ahead_m: [25.0, 180.0]
  stopped_count: 0
  ego:
    lane: 1
    initial_speed_mps: 20.0
    speed_schedule: [[0.0, 24.0], [8.0, 16.0], [14.0, 26.0]]
export: {}
