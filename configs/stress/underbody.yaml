# Under-body return rate (data side).
parameter: underbody_probability
values: [0.0, 0.3, 0.6, 0.9]
sim_config: ../sim/highway.yaml
bench_config: ../bench/default.yaml
scenes: 2
scene_seconds: 6.0
seed: 0
workers: 2
