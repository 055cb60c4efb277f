"""Training and evaluation samples/s of the tiny Qwen3-VL on CPU, and the share of time in data loading + image
processing (JPEG decode, resize, patchify, tokenise, answer mask) versus the model (forward, backward, step).

    python benchmarks/bench_train.py [--qa BENCH/qa_radar.jsonl] [--config configs/train/tiny_cpu.yaml] [--steps 20]

Two input settings in the same run: `baseline` (the records' own images through the processor on every step, no
cache, no crops: the configuration before image caching) and `config` (the input options of --config: cached
patches, marker crops, stacked frames). Reported: samples/s, data share, and the ratio config / baseline.
Without --qa it writes a synthetic QA set at the frame size of --frame-size (default 800x450).
"""
from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # as the star-vlm commands: set before torch is imported
import torch  # noqa: E402

from star_vlm.evaluate.records import read_qa  # noqa: E402
from star_vlm.evaluate.synthetic import write_synthetic_qa
from star_vlm.models.inputs import prompt_batch, train_batch
from star_vlm.models.loading import set_determinism
from star_vlm.models.tiny import build_tiny
from star_vlm.models.visual import VisualEncoder, VisualOptions
from star_vlm.train import make_optimizer
from star_vlm.train_config import load_train_config


def measure(records, cfg, options: VisualOptions, steps: int, eval_batches: int) -> dict:
    d, o = cfg.data, cfg.optim
    torch.manual_seed(cfg.seed)
    model, processor = build_tiny([r.question + " " + r.answer for r in records], cfg.model.tiny, cfg.seed,
                                  d.min_pixels, d.max_pixels)
    encoder = VisualEncoder(processor, options)
    t0 = time.perf_counter()
    encoder.prepare(records)
    t_prepare = time.perf_counter() - t0
    optimizer = make_optimizer(model.parameters(), cfg)
    bs = o.batch_size
    t_data = t_model = 0.0
    model.train()
    for step in range(steps + 1):  # step 0 is a warm-up, not timed
        chunk = [records[(step * bs + i) % len(records)] for i in range(bs)]
        t0 = time.perf_counter()
        batch = train_batch(encoder, chunk)
        t1 = time.perf_counter()
        model(**batch).loss.backward()
        optimizer.step()
        optimizer.zero_grad(set_to_none=True)
        t2 = time.perf_counter()
        if step:
            t_data, t_model = t_data + t1 - t0, t_model + t2 - t1
    model.eval()
    e_data = e_model = 0.0
    with torch.no_grad():
        for b in range(eval_batches):
            chunk = [records[(b * bs + i) % len(records)] for i in range(bs)]
            t0 = time.perf_counter()
            batch = prompt_batch(encoder, chunk)
            t1 = time.perf_counter()
            model.generate(**batch, max_new_tokens=24, do_sample=False, pad_token_id=processor.tokenizer.pad_token_id)
            t2 = time.perf_counter()
            e_data, e_model = e_data + t1 - t0, e_model + t2 - t1
    return {"options": options.__dict__, "prepare_s": round(t_prepare, 2),
            "visual_tokens_per_record": int(batch["image_grid_thw"].prod(dim=1).sum()) // 4 // bs,
            "train_samples_per_s": round(steps * bs / (t_data + t_model), 2),
            "train_data_share": round(t_data / (t_data + t_model), 3),
            "eval_samples_per_s": round(eval_batches * bs / (e_data + e_model), 2),
            "eval_data_share": round(e_data / (e_data + e_model), 3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--qa", default=None)
    ap.add_argument("--config", default="configs/train/tiny_cpu.yaml")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--eval-batches", type=int, default=4)
    ap.add_argument("--records", type=int, default=512, help="records used (the first N of --qa)")
    ap.add_argument("--frame-size", default="800x450")
    args = ap.parse_args()
    cfg = load_train_config(args.config)
    set_determinism(cfg.torch_threads)
    d = cfg.data
    with tempfile.TemporaryDirectory() as tmp:
        w, h = (int(v) for v in args.frame_size.split("x"))
        qa = args.qa or write_synthetic_qa(tmp, 96, seed=0, size=(w, h), frames=d.max_frames)
        records = read_qa(qa)[:args.records]
        baseline = measure(records, cfg, VisualOptions(d.max_frames, d.max_pixels), args.steps, args.eval_batches)
        configured = measure(records, cfg, VisualOptions.of(d), args.steps, args.eval_batches)
    result = {"config": args.config, "load_avg_1_5_15": [round(v, 2) for v in os.getloadavg()], "qa": str(args.qa or f"synthetic {args.frame_size}"),
              "torch_threads": torch.get_num_threads(), "batch_size": cfg.optim.batch_size,
              "baseline": baseline, "config_inputs": configured,
              "train_speedup": round(configured["train_samples_per_s"] / baseline["train_samples_per_s"], 2),
              "eval_speedup": round(configured["eval_samples_per_s"] / baseline["eval_samples_per_s"], 2)}
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
