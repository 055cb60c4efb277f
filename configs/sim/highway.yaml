# Default scene: 3-lane highway, free flow with a broken-down vehicle (and its queue) in the right lane,
# cars parked on the hard shoulder, guardrails, posts and signs. The ego drives IDM/MOBIL with a speed schedule.
seed: 0
scenes: 2
scene_seconds: 20.0
rig_file: ../rig/nuscenes.yaml
traffic:
  scenario: highway
  lanes_count: 3
  vehicles_count: 30
  density_veh_per_km_lane: 18.0
  traffic_speed_mps: [20.0, 30.0]
  parked_count: 4
  stopped_count: 1
  ego:
    lane: 1
    initial_speed_mps: 22.0
    speed_schedule: [[0.0, 26.0], [6.0, 17.0], [12.0, 30.0]]
export: {}
