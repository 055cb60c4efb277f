"""`star-vlm experiment label-noise --out OUT [--config FILE] [--set key=value]`: experiments that need truth."""
from __future__ import annotations

import argparse
from pathlib import Path

HELP = "experiments only the simulator's truth allows (label-noise: pipeline labels vs truth labels)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from star_vlm.experiment.label_noise import DEFAULT_CONFIG

    parser.add_argument("name", choices=["label-noise"], help="the experiment")
    parser.add_argument("--out", type=Path, required=True, help="output directory (report.md, results.json)")
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG, help="experiment YAML (default: %(default)s)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE")


def main(args: argparse.Namespace) -> int:
    from star_vlm.experiment.label_noise import load_label_noise_config, run_label_noise

    report = run_label_noise(args.out, load_label_noise_config(args.config, args.overrides))
    print(f"star-vlm experiment {args.name}: report -> {report}")
    return 0
