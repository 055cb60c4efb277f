"""Training and evaluation samples/s of the tiny Qwen3-VL on CPU, and the share of time in data loading + image
processing (JPEG decode, resize, patchify, tokenise, answer mask) versus the model (forward, backward, step).

    python benchmarks/bench_train.py [--qa BENCH/qa_radar.jsonl] [--config configs/train/tiny_cpu.yaml] [--steps 20]

Without --qa it writes a synthetic QA set at the frame size of --frame-size (default 800x450).
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time

import torch

from star_vlm.evaluate.records import read_qa
from star_vlm.evaluate.synthetic import write_synthetic_qa
from star_vlm.models.inputs import prompt_batch, train_batch
from star_vlm.models.tiny import build_tiny
from star_vlm.train_config import load_train_config


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--qa", default=None)
    ap.add_argument("--config", default="configs/train/tiny_cpu.yaml")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--eval-batches", type=int, default=4)
    ap.add_argument("--frame-size", default="800x450")
    args = ap.parse_args()
    cfg = load_train_config(args.config)
    d, o = cfg.data, cfg.optim
    with tempfile.TemporaryDirectory() as tmp:
        w, h = (int(v) for v in args.frame_size.split("x"))
        qa = args.qa or write_synthetic_qa(tmp, 96, seed=0, size=(w, h), frames=d.max_frames)
        records = read_qa(qa)
        torch.manual_seed(cfg.seed)
        model, processor = build_tiny([r.question + " " + r.answer for r in records], cfg.model.tiny, cfg.seed,
                                      d.min_pixels, d.max_pixels)
        optimizer = torch.optim.AdamW(model.parameters(), lr=o.lr)
        bs = o.batch_size
        t_data = t_model = 0.0
        model.train()
        for step in range(args.steps + 1):  # step 0 is a warm-up, not timed
            chunk = [records[(step * bs + i) % len(records)] for i in range(bs)]
            t0 = time.perf_counter()
            batch = train_batch(processor, chunk, d.max_frames, d.max_pixels)
            t1 = time.perf_counter()
            model(**batch).loss.backward()
            optimizer.step()
            optimizer.zero_grad(set_to_none=True)
            t2 = time.perf_counter()
            if step:
                t_data, t_model = t_data + t1 - t0, t_model + t2 - t1
        train_sps = args.steps * bs / (t_data + t_model)
        model.eval()
        e_data = e_model = 0.0
        with torch.no_grad():
            for b in range(args.eval_batches):
                chunk = [records[(b * bs + i) % len(records)] for i in range(bs)]
                t0 = time.perf_counter()
                batch = prompt_batch(processor, chunk, d.max_frames, d.max_pixels)
                t1 = time.perf_counter()
                model.generate(**batch, max_new_tokens=24, do_sample=False,
                               pad_token_id=processor.tokenizer.pad_token_id)
                t2 = time.perf_counter()
                e_data, e_model = e_data + t1 - t0, e_model + t2 - t1
        eval_sps = args.eval_batches * bs / (e_data + e_model)
        result = {
            "config": args.config, "qa": str(args.qa or f"synthetic {args.frame_size}"),
            "torch_threads": torch.get_num_threads(), "params": sum(p.numel() for p in model.parameters()),
            "batch_size": bs, "max_frames": d.max_frames, "max_pixels": d.max_pixels,
            "train_samples_per_s": round(train_sps, 2),
            "train_data_share": round(t_data / (t_data + t_model), 3),
            "eval_samples_per_s": round(eval_sps, 2), "eval_new_tokens": 24,
            "eval_data_share": round(e_data / (e_data + e_model), 3),
            "train_steps_in_5_min": int(300 * train_sps / bs),
        }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
