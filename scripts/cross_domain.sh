#!/usr/bin/env bash
# Cross-domain runs with one scorer: train on sim, evaluate on real; train on real, evaluate on sim.
#
#   scripts/cross_domain.sh SIM_ROOT REAL_ROOT OUT [TRAIN_CONFIG] [MODEL]
#
# SIM_ROOT: a `simradar generate` dataroot (v1.0-sim); REAL_ROOT: a nuScenes dataroot holding $REAL_VERSION
# (default v1.0-mini; on a machine without real data, a second sim dataroot with REAL_VERSION=v1.0-sim).
# TRAIN_CONFIG: configs/train/*.yaml (default tiny_cpu.yaml); MODEL: base checkpoint dir (sets model.path).
# Writes OUT/{bench_sim,bench_real}/ (QA sets), OUT/train_{sim,real}/ (models), OUT/eval_<train>_on_<test>/
# (predictions.jsonl + metrics.json from `star-vlm eval`, the same scorer everywhere), and OUT/compare/ (the
# sim-to-real statistics of the two datasets), then prints the 2x2 table of eval metrics.
set -euo pipefail
if [ $# -lt 3 ]; then sed -n 2,12p "$0"; exit 2; fi
SIM_ROOT=$1; REAL_ROOT=$2; OUT=$3
TRAIN_CONFIG=${4:-configs/train/tiny_cpu.yaml}; MODEL=${5:-}
SIM_VERSION=${SIM_VERSION:-v1.0-sim}; REAL_VERSION=${REAL_VERSION:-v1.0-mini}
STAR=${STAR_VLM:-star-vlm}
mkdir -p "$OUT"

"$STAR" compare --sim "$SIM_ROOT" --sim-version "$SIM_VERSION" --real "$REAL_ROOT" --real-version "$REAL_VERSION" \
  --out "$OUT/compare" --no-progress
"$STAR" bench "$SIM_ROOT" --version "$SIM_VERSION" --out "$OUT/bench_sim" --overwrite --no-progress
"$STAR" bench "$REAL_ROOT" --version "$REAL_VERSION" --out "$OUT/bench_real" --overwrite --no-progress

qa() { echo --qa "$OUT/bench_$1/qa_radar.jsonl" --qa "$OUT/bench_$1/qa_anno.jsonl" --qa "$OUT/bench_$1/qa_ego.jsonl"; }
for domain in sim real; do
  model_arg=(); if [ -n "$MODEL" ]; then model_arg=(--model "$MODEL"); fi
  # shellcheck disable=SC2046
  "$STAR" train --config "$TRAIN_CONFIG" "${model_arg[@]}" $(qa "$domain") \
    --out "$OUT/train_$domain"
done
for train in sim real; do
  for test in sim real; do
    # shellcheck disable=SC2046
    "$STAR" eval --model "$OUT/train_$train/final" $(qa "$test") --split eval --out "$OUT/eval_${train}_on_${test}"
  done
done
"${PYTHON:-python}" - "$OUT" <<'PY'
import json, sys
from pathlib import Path
out = Path(sys.argv[1])
print("train \\ eval | sim | real")
for train in ("sim", "real"):
    cells = []
    for test in ("sim", "real"):
        m = json.loads((out / f"eval_{train}_on_{test}" / "metrics.json").read_text())
        cells.append(json.dumps(m["label"]["all"], sort_keys=True)[:120])
    print(f"{train} | " + " | ".join(cells))
PY
