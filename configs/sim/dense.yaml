# Dense traffic on a 4-lane highway: short gaps, many lane changes, several stopped vehicles.
seed: 1
scenes: 2
scene_seconds: 20.0
rig_file: ../rig/nuscenes.yaml
traffic:
  scenario: highway
  lanes_count: 4
  vehicles_count: 60
  density_veh_per_km_lane: 35.0
  traffic_speed_mps: [16.0, 28.0]
  parked_count: 5
  stopped_count: 2
  ego:
    lane: 1
    initial_speed_mps: 18.0
    speed_schedule: [[0.0, 22.0], [7.0, 14.0], [13.0, 26.0]]
export: {}
