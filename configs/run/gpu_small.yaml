# The main job at GPU scale (scripts/gpu_small.sh): 24 + 24 scenes x 20 s of highway and urban traffic, the
# ~35 M-parameter Qwen3-VL of configs/train/gpu_small.yaml, evaluation against truth on the held-out scenes.
sim:
  - name: highway
    config: configs/sim/highway.yaml
    scenes: 24
    scene_seconds: 20.0
    seed: 0
    workers: 8
    overrides: [export.camera_frames=keyframes_and_previous, export.frames_before_keyframe=3]
  - name: urban
    config: configs/sim/urban.yaml
    scenes: 24
    scene_seconds: 20.0
    seed: 1
    workers: 8
    overrides: [export.camera_frames=keyframes_and_previous, export.frames_before_keyframe=3]
bench:
  config: configs/bench/default.yaml
  overrides: [frames.count=2, frames.stride=3, split.eval_fraction=0.2]
train:
  config: configs/train/gpu_small.yaml
  overrides: []
eval:
  batch_size: 128
  max_records_per_group: 1000
  seed: 0
  flow_camera_height_m: 1.51
