# The paper's setting: full SFT of Qwen3-VL-4B-Instruct on STAR-Bench radar QA (motion + radial + ego velocity),
# 4 GPUs, bf16. Not run here. Give the local checkpoint with --model (no hub access is assumed):
#   accelerate launch --num_processes 4 -m star_vlm.cli train --config configs/train/qwen3vl_4b.yaml \
#     --model /path/to/Qwen3-VL-4B-Instruct --qa BENCH/qa_radar.jsonl --qa BENCH/qa_ego.jsonl --out runs/qwen3vl_4b
seed: 0
output_dir: runs/qwen3vl_4b
model:
  path: /path/to/Qwen3-VL-4B-Instruct   # placeholder: replaced by --model
  lora: null                           # full fine-tuning; set {r: 16, alpha: 32} for LoRA on smaller GPUs
  gradient_checkpointing: true
  bf16: true
data:
  qa_files: [bench/qa_radar.jsonl, bench/qa_ego.jsonl]
  split: train
  sources: [radar, ego]
  mixture: {motion: 0.4, radial_velocity: 0.4, ego_velocity: 0.2}
  max_frames: 4
  min_pixels: 65536
  max_pixels: 401408    # 896x448 at 16 px patches
  num_workers: 4
optim:
  lr: 1.0e-5
  weight_decay: 0.0
  betas: [0.9, 0.999]
  schedule: cosine
  warmup_steps: 100
  min_lr_ratio: 0.0
  batch_size: 4          # per GPU; 4 GPUs x 4 x 4 accumulation = 64 samples per step
  grad_accum_steps: 4
  max_steps: 3000
  max_grad_norm: 1.0
save_every_steps: 500
keep_checkpoints: 2
log_every_steps: 10
resume: true
