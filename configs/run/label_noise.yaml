# `star-vlm experiment label-noise`: train the tiny Qwen3-VL on pipeline labels and on truth labels of the same
# scenes (a main-job output folder), 3 seeds each, and score both against truth on the same held-out records.
# Six trainings: 250 steps each (the main job's 2,000 steps take 12.6 min on 2 idle cores: ~75 min for six).
run_dir: runs/default
seeds: [0, 1, 2]
train:
  config: configs/train/tiny_cpu.yaml
  overrides: [optim.max_steps=250, optim.warmup_steps=20]
eval:
  batch_size: 32
  max_records_per_group: 100
  seed: 0
