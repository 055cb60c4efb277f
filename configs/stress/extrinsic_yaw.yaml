# Radar-to-camera extrinsic yaw error (pipeline side: scenes generated once).
parameter: extrinsic_yaw_error_deg
values: [0.0, 0.5, 1.0, 1.5, 2.0]
sim_config: ../sim/highway.yaml
bench_config: ../bench/default.yaml
scenes: 2
scene_seconds: 6.0
seed: 0
workers: 2
