# GPU recipe (not run in this project's sessions so far: no accelerator was lent): a Qwen3-VL-architecture model of
# ~35 M parameters trained from scratch on a larger simulated set (configs/run/gpu_small.yaml) in <= 8 min on one
# H100. bf16 autocast through Accelerate keeps fp32 master weights and fp32 AdamW state.
# `scripts/gpu_small.sh` runs it end to end (simulate, bench, train, evaluate against truth).
seed: 0
output_dir: runs/gpu_small/model
model:
  path: null
  tiny:
    vocab_size: 1024
    hidden_size: 512
    intermediate_size: 1536
    num_hidden_layers: 8
    num_attention_heads: 8
    num_key_value_heads: 4
    head_dim: 64
    vision_depth: 6
    vision_hidden_size: 384
    vision_intermediate_size: 1024
    vision_num_heads: 6
    patch_size: 16
    vision_position_grid: 32
  lora: null
  gradient_checkpointing: false
  bf16: true
data:
  qa_files: [bench/qa_radar.jsonl, bench/qa_anno.jsonl, bench/qa_ego.jsonl]
  split: train
  sources: [radar, anno, ego]
  mixture: {motion: 0.4, radial_velocity: 0.4, ego_velocity: 0.2}
  balance_motion: true
  moving_share: 0.4
  max_frames: 2
  min_pixels: 4096
  max_pixels: 114688     # ~448x256 per frame: 28x16 patches, 112 visual tokens after the 2x2 merge
  num_workers: 8         # image decoding + patching in worker processes (the cache is filled before they fork)
  cache_images: true
  marker_crop_px: 96
  stack_frames: true
optim:
  lr: 6.0e-4
  weight_decay: 0.05
  betas: [0.9, 0.95]
  schedule: cosine
  warmup_steps: 200
  min_lr_ratio: 0.05
  batch_size: 64
  grad_accum_steps: 1
  max_steps: 4000
  max_grad_norm: 1.0
save_every_steps: 1000
keep_checkpoints: 1
log_every_steps: 20
resume: true
torch_threads: 2
