"""`star-vlm stress --config configs/stress/NAME.yaml --out OUT`: one parameter swept, audit metrics per point."""
from __future__ import annotations

import argparse
import sys

HELP = "sweep one data or pipeline parameter; audit metrics (and optionally a model's) per point -> stress.json"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", required=True, help="stress YAML, e.g. configs/stress/extrinsic_yaw.yaml")
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a stress config key, e.g. --set workers=1 (repeatable)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def main(args: argparse.Namespace) -> int:
    from star_vlm.stress.config import load_stress_config
    from star_vlm.stress.run import STRESS_FILE, run_stress

    cfg, parameter = load_stress_config(args.config, args.set)
    result = run_stress(cfg, parameter, args.out, progress=not args.no_progress)
    f1 = ", ".join(f"{r['value']:g}: {r['metrics']['filter.paper.f1']:.3f}" for r in result["points"]
                   if r["metrics"]["filter.paper.f1"] is not None)
    print(f"star-vlm stress: {parameter.name} filter F1 {{{f1}}} -> {args.out}/{STRESS_FILE}", file=sys.stderr)
    return 0
