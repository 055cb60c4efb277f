# City street like nuScenes (Boston / Singapore): two lanes each way, a signalised cross street every 110 m,
# cars, vans and trucks parked along both kerbs, buses, vans and trucks in traffic, building fronts, street lights,
# signs, signal poles and Jersey barriers. Traffic and the ego stop at red lights and start on green.
seed: 0
scenes: 2
scene_seconds: 20.0
rig_file: ../rig/nuscenes.yaml
traffic:
  scenario: urban
  lanes_count: 2
  lane_width_m: 3.3
  speed_limit_mps: 13.9  # 50 km/h
  # Traffic density from v1.0-mini: 18.9 cars, 1.6 trucks and 0.9 buses annotated per sample (instance.json), about
  # 21 vehicles around the ego; this street gives 21.7 within 50 m (3 scenes x 12 s), 30 with the 24 + 16 of before.
  vehicles_count: 14
  density_veh_per_km_lane: 45.0
  ahead_fraction: 0.7
  traffic_speed_mps: [8.0, 13.0]
  parked_count: 0
  stopped_count: 0
  classes:
    car: {category: vehicle.car, share: 0.6, width_m: [1.75, 1.95], length_m: [4.2, 4.9], height_m: [1.4, 1.55],
          rcs_dbsm: 10.0, colors_rgb: [[200, 200, 205], [30, 30, 35], [240, 240, 240], [120, 125, 130],
                                       [150, 20, 25], [25, 50, 120], [60, 80, 60]]}
    van_suv: {category: vehicle.car, share: 0.2, width_m: [1.9, 2.05], length_m: [4.7, 5.6], height_m: [1.7, 2.3],
              rcs_dbsm: 12.0, colors_rgb: [[240, 240, 240], [200, 200, 205], [30, 30, 35], [25, 50, 120]]}
    truck: {category: vehicle.truck, share: 0.1, width_m: [2.3, 2.55], length_m: [6.5, 10.0], height_m: [2.8, 3.8],
            rcs_dbsm: 18.0, colors_rgb: [[230, 230, 225], [180, 40, 30], [40, 70, 140], [235, 200, 40]]}
    bus: {category: vehicle.bus.rigid, share: 0.1, width_m: [2.5, 2.55], length_m: [11.0, 12.5], height_m: [3.0, 3.4],
          rcs_dbsm: 20.0, colors_rgb: [[240, 240, 240], [230, 180, 30], [30, 110, 60]]}
  ego:
    lane: 1
    initial_speed_mps: 11.0
    speed_schedule: [[0.0, 14.0], [9.0, 9.0], [14.0, 14.0]]
    accel_max_mps2: 1.5
    decel_max_mps2: 2.5
  scenery:
    guardrails: false
  view_ahead_m: 200.0
  view_behind_m: 60.0
  view_lateral_m: 80.0
  scenery_behind_m: 50.0
  scenery_beyond_m: 200.0
  despawn_behind_m: 100.0
  urban:
    opposing_lanes_count: 2
    block_length_m: 110.0
    first_intersection_ahead_m: 70.0
    cross_vehicles_count: 8
    parking_width_m: 2.6
    arrival_rate_vps: 0.1  # queues waiting at the red lights at the start
    parking_occupancy: 0.7
    parked_classes: {car: 0.66, van_suv: 0.24, truck: 0.10}
    # The ego's first signal turns red 8-14 s before the scene starts: the ego stops behind its queue and restarts.
    signals: {cycle_s: 40.0, main_green_s: 18.0, clearance_s: 2.0, first_red_at_s: [-14.0, -8.0]}
export:
  location: simradar-urban
