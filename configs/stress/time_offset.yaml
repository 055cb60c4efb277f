# Radar-camera time offset (pipeline side).
parameter: time_offset_ms
values: [0.0, 25.0, 50.0, 100.0]
sim_config: ../sim/highway.yaml
bench_config: ../bench/default.yaml
scenes: 2
scene_seconds: 6.0
seed: 0
workers: 2
