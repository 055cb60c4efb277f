# The main job (`star-vlm run`): simulate -> STAR-Bench -> audit -> train the tiny Qwen3-VL -> evaluate it and the
# baselines -> OUT/report.md. Budget: <= 15 min on 2 CPU cores. Paths are relative to the repository root.
sim:
  config: configs/sim/highway.yaml
  scenes: 8
  scene_seconds: 12.0
  seed: 0
  overrides:
    - export.camera_frames=keyframes_and_previous
    - export.frames_before_keyframe=2
bench:
  config: configs/bench/default.yaml
  overrides:
    - frames.count=2
    - frames.stride=2
    - split.eval_fraction=0.25
train:
  config: configs/train/tiny_cpu.yaml
  overrides: []
eval:
  batch_size: 16
  max_records_per_group: 300   # held-out records per (source, task) scored by every method (0 = all)
  seed: 0
  flow_camera_height_m: 1.51
