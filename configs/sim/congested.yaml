# Stop-and-go: a leader in every lane cycles cruise -> stop -> hold -> go, so queues form and dissolve;
# the ego stops and starts in the jam. Plus a broken-down vehicle and parked cars on the shoulder.
seed: 2
scenes: 2
scene_seconds: 20.0
rig_file: ../rig/nuscenes.yaml
traffic:
  scenario: highway
  lanes_count: 3
  vehicles_count: 40
  density_veh_per_km_lane: 45.0
  ahead_fraction: 0.6
  traffic_speed_mps: [10.0, 16.0]
  parked_count: 4
  stopped_count: 1
  stopped_ahead_m: [150.0, 240.0]
  stop_and_go:
    leader_ahead_m: [40.0, 90.0]
    cruise_speed_mps: 9.0
    cruise_s: 5.0
    stop_s: 4.0
  ego:
    initial_speed_mps: 8.0
    speed_schedule: [[0.0, 14.0]]
export: {}
