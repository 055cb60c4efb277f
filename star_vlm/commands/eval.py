"""`star-vlm eval --model PATH --qa FILE.jsonl --out OUT`: predictions.jsonl + metrics.json."""
from __future__ import annotations

import argparse

HELP = "generate answers with a Qwen-VL checkpoint on QA records and score them"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", required=True, help="local Qwen-VL checkpoint dir (e.g. a train run's final/)")
    parser.add_argument("--qa", required=True, action="append", help="QA JSONL file (repeatable)")
    parser.add_argument("--out", required=True, help="output dir")
    parser.add_argument("--split", default="eval", help="records of this split ('all' for every split)")
    parser.add_argument("--source", default="all", help="radar | anno | ego | all")
    parser.add_argument("--truth", default=None, help="JSON {id: exact value} to score against truth too")
    parser.add_argument("--batch-size", type=int, default=8)
    parser.add_argument("--max-new-tokens", type=int, default=32)
    parser.add_argument("--max-frames", type=int, default=None, help="default: as trained (else 2)")
    parser.add_argument("--max-pixels", type=int, default=None, help="per frame; default: as trained")
    parser.add_argument("--device", default=None, help="cpu | cuda (default: cuda when available)")


def main(args: argparse.Namespace) -> int:
    from pathlib import Path

    from star_vlm.evaluate.generate import evaluate
    from star_vlm.evaluate.records import read_truth
    from star_vlm.evaluate.summary import summary_table

    truth = read_truth(args.truth) if args.truth else None
    metrics = evaluate(args.model, args.qa, args.out, split=args.split, source=args.source, truth=truth,
                       batch_size=args.batch_size, max_new_tokens=args.max_new_tokens, max_frames=args.max_frames,
                       max_pixels=args.max_pixels, device=args.device)
    print(summary_table(metrics))
    print(f"metrics (all numbers): {Path(args.out) / 'metrics.json'}")
    return 0
