# Radar azimuth noise (data side).
parameter: radar_azimuth_noise_deg
values: [0.1, 0.3, 0.6, 1.2]
sim_config: ../sim/highway.yaml
bench_config: ../bench/default.yaml
scenes: 2
scene_seconds: 6.0
seed: 0
workers: 2
