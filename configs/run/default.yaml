# The main job (`star-vlm run`): simulate highway and urban data -> the STAR-Bench pipeline once per dataset (bench
# and audit both read it) -> train the tiny Qwen3-VL on both -> evaluate it and the baselines against labels and
# truth -> OUT/report.md. Budget: <= 15 min on 2 idle CPU cores. Paths are relative to the repository root.
sim:
  - name: highway
    config: configs/sim/highway.yaml
    scenes: 4
    scene_seconds: 12.0
    seed: 0
    overrides:
      - export.camera_frames=keyframes_and_previous
      - export.frames_before_keyframe=3   # frames.stride 3 below: 250 ms between the two frames
      - export.lidar_sweeps=keyframes_and_previous   # the audit's lidar filters read the keyframe sweep only
  - name: urban
    config: configs/sim/urban.yaml
    scenes: 4
    scene_seconds: 12.0
    seed: 1                               # its own seed: tokens (and so QA ids) are drawn from the seed
    overrides:
      - export.camera_frames=keyframes_and_previous
      - export.frames_before_keyframe=3
      - export.lidar_sweeps=keyframes_and_previous
bench:
  config: configs/bench/default.yaml
  overrides:
    - frames.count=2
    - frames.stride=3
    - split.eval_fraction=0.25
train:
  config: configs/train/tiny_cpu.yaml
  overrides: []
eval:
  batch_size: 32
  max_records_per_group: 250   # held-out records per (domain, source, task) scored by every method (0 = all)
  seed: 0
  flow_camera_height_m: 1.51
