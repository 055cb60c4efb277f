#!/usr/bin/env bash
# GPU recipe: simulate a larger highway + urban set, build STAR-Bench, train the ~35 M-parameter Qwen3-VL of
# configs/train/gpu_small.yaml from scratch on one GPU (bf16 autocast, fp32 master weights), evaluate it and the
# baselines against truth -> OUT/report.md. Usage: scripts/gpu_small.sh [OUT] (default runs/gpu_small).
# Needs a CUDA torch in .venv; nothing is downloaded.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-runs/gpu_small}"
PY=.venv/bin/python
"$PY" -c "import torch, sys; sys.exit(0 if torch.cuda.is_available() else 'gpu_small.sh: no CUDA device visible to torch')"
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader || true
exec "$PY" -m star_vlm.cli run --config configs/run/gpu_small.yaml --out "$OUT"
