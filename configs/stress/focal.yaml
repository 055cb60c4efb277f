# Focal-length normalisation (pipeline side; the audit metrics do not depend on it, a model's do).
parameter: f_norm_px
values: [600.0, 1000.0, 1266.417]
sim_config: ../sim/highway.yaml
bench_config: ../bench/default.yaml
scenes: 2
scene_seconds: 6.0
seed: 0
workers: 2
