# Multipath ghost rate (data side).
parameter: ghost_probability
values: [0.0, 0.15, 0.3, 0.6]
sim_config: ../sim/highway.yaml
bench_config: ../bench/default.yaml
scenes: 2
scene_seconds: 6.0
seed: 0
workers: 2
