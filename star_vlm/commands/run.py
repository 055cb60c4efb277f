"""`star-vlm run`: the main job on the embedded default (see star_vlm.main_job)."""
from __future__ import annotations

import argparse
from pathlib import Path

HELP = "main job: simulate, build STAR-Bench, audit, train the tiny model, evaluate it and the baselines, report"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from star_vlm.main_job import DEFAULT_RUN_CONFIG

    parser.add_argument("--out", type=Path, default=Path("runs/default"), help="output directory (default: %(default)s)")
    parser.add_argument("--config", type=Path, default=DEFAULT_RUN_CONFIG, help="run YAML (default: %(default)s)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE")


def main(args: argparse.Namespace) -> int:
    from star_vlm.main_job import load_run_config, run_main_job

    report = run_main_job(args.out, load_run_config(args.config, args.overrides))
    print(f"star-vlm run: report -> {report}")
    return 0
