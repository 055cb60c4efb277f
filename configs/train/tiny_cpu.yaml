# The CPU default: a tiny randomly initialised Qwen3-VL (real architecture, ~1.5 M parameters) trained from scratch
# on STAR-Bench radar, anno and ego records, jointly on motion, radial velocity and ego velocity, with the input
# options of docs/TRAINING.md (cached patches, 64 px marker crops, the 2 frames stacked in one temporal patch).
# 2,000 steps: the step budget fills the main job's 15 min on 2 idle cores (2,000 steps trained in 12.6 min there).
# `star-vlm train --config configs/train/tiny_cpu.yaml --qa BENCH/qa_radar.jsonl --qa BENCH/qa_anno.jsonl
#  --qa BENCH/qa_ego.jsonl --out OUT`
seed: 0
output_dir: runs/tiny_cpu
model:
  path: null            # null: build the tiny Qwen3-VL below; a checkpoint dir fine-tunes that instead
  tiny:
    vocab_size: 512
    hidden_size: 128
    intermediate_size: 384
    num_hidden_layers: 3
    num_attention_heads: 4
    num_key_value_heads: 2
    head_dim: 32
    vision_depth: 2
    vision_hidden_size: 96
    vision_intermediate_size: 256
    vision_num_heads: 4
    patch_size: 16
    vision_position_grid: 16
  lora: null
  gradient_checkpointing: false
  bf16: false
data:
  qa_files: [bench/qa_radar.jsonl, bench/qa_anno.jsonl, bench/qa_ego.jsonl]
  split: train
  sources: [radar, anno, ego]
  mixture: {motion: 0.3, radial_velocity: 0.5, ego_velocity: 0.2}
  balance_motion: true   # radar motion labels are ~80% static: without balancing the model answers 'static' always
  balance_velocity: true # the same for radial velocity: else the static points' -v_ego cos(az) is learnt as a constant
  moving_share: 0.4
  max_frames: 2          # last two frames (the keyframe with the arrow last)
  min_pixels: 4096
  max_pixels: 28672      # ~224x128 per frame: 14x8 patches of 16 px, 28 visual tokens after the 2x2 merge
  num_workers: 0
  cache_images: true     # patches of each frame computed once (star_vlm.models.visual)
  marker_crop_px: 64     # + a 64 px crop around the queried pixel at full working resolution, per frame
  stack_frames: true     # the 2 frames as the 2 temporal slices of one patch: the patch embedding sees the motion
optim:
  lr: 1.0e-3
  weight_decay: 0.01
  betas: [0.9, 0.95]
  schedule: cosine
  warmup_steps: 20
  min_lr_ratio: 0.1
  batch_size: 16
  grad_accum_steps: 1
  max_steps: 2000
  max_grad_norm: 1.0
save_every_steps: 500
keep_checkpoints: 1
log_every_steps: 10
resume: true
