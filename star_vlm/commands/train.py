"""`star-vlm train --config configs/train/NAME.yaml [--set key=value ...]`."""
from __future__ import annotations

import argparse

HELP = "fine-tune a Qwen-VL model (or the tiny local one) on STAR-Bench QA records"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", default="configs/train/tiny_cpu.yaml", help="training YAML (default tiny_cpu)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a config value, e.g. --set optim.max_steps=50 (repeatable)")
    parser.add_argument("--model", default=None, help="local Qwen-VL checkpoint dir (sets model.path)")
    parser.add_argument("--qa", action="append", default=None, help="QA JSONL file (sets data.qa_files; repeatable)")
    parser.add_argument("--out", default=None, help="output dir (sets output_dir)")


def main(args: argparse.Namespace) -> int:
    import json

    from star_vlm.train import train
    from star_vlm.train_config import load_train_config

    overrides = list(args.overrides)
    if args.model:
        overrides.append(f"model.path={args.model}")
    if args.qa:
        overrides.append(f"data.qa_files={json.dumps(args.qa)}")
    if args.out:
        overrides.append(f"output_dir={args.out}")
    final = train(load_train_config(args.config, overrides))
    print(final)
    return 0
