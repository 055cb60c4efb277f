# Radar radial-velocity noise (data side: scenes regenerated per point).
parameter: radar_velocity_noise_mps
values: [0.05, 0.15, 0.3, 0.6]
sim_config: ../sim/highway.yaml
bench_config: ../bench/default.yaml
scenes: 2
scene_seconds: 6.0
seed: 0
workers: 2
