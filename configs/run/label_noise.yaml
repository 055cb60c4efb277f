# `star-vlm experiment label-noise`: train the tiny Qwen3-VL on pipeline labels and on truth labels of the same
# scenes (a main-job output folder), 3 seeds each, and score both against truth on the same held-out records.
# Six trainings: a shorter schedule than the main job's keeps it to ~15 min on 2 idle CPU cores.
run_dir: runs/default
seeds: [0, 1, 2]
train:
  config: configs/train/tiny_cpu.yaml
  overrides: [optim.max_steps=400, optim.warmup_steps=20]
eval:
  batch_size: 32
  max_records_per_group: 150
  seed: 0
