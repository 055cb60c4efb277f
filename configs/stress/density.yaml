# Traffic density (data side).
parameter: traffic_density_veh_per_km_lane
values: [8.0, 18.0, 30.0]
sim_config: ../sim/highway.yaml
bench_config: ../bench/default.yaml
scenes: 2
scene_seconds: 6.0
seed: 0
workers: 2
