# Lateral radar-to-ego translation error (pipeline side).
parameter: extrinsic_translation_error_m
values: [0.0, 0.1, 0.25, 0.5]
sim_config: ../sim/highway.yaml
bench_config: ../bench/default.yaml
scenes: 2
scene_seconds: 6.0
seed: 0
workers: 2
