"""`star-vlm compare --sim DIR --real ROOT --out OUT`: sim-to-real statistics, distances and report."""
from __future__ import annotations

import argparse
import sys

from star_vlm.config import DEFAULT_CONFIG, load_bench_config

HELP = "compare a simulated dataset with a real one (or another sim): statistics, W1/KS distances, report.md"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sim", required=True, help="simulated nuScenes-format dataroot")
    parser.add_argument("--sim-version", default="v1.0-sim", help="table folder of --sim (default: %(default)s)")
    real = parser.add_mutually_exclusive_group(required=True)
    real.add_argument("--real", help="real nuScenes dataroot (or a second sim dataroot), or a folder of loose real "
                                     "radar .pcd files (then only the radar-file statistics have a real side)")
    real.add_argument("--real-samples", help="samples_real.npz of an earlier compare, instead of --real")
    parser.add_argument("--real-version", default="v1.0-mini", help="table folder of --real (default: %(default)s)")
    parser.add_argument("--real-sizes", help="with a loose-pcd --real folder: a size list ('<path> <bytes>' lines); "
                                             "the keyframe counts of the radar channel come from the sizes")
    parser.add_argument("--out", required=True, help="output directory (compare.json, report.md, figures/)")
    parser.add_argument("--config", default=str(DEFAULT_CONFIG), help="bench YAML (default: %(default)s)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a bench config key (repeatable)")
    parser.add_argument("--no-plots", action="store_true", help="compare.json only (no figures, no report.md)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def main(args: argparse.Namespace) -> int:
    from star_vlm.compare.run import COMPARE_FILE, run_compare

    cfg = load_bench_config(args.config, args.set)
    result = run_compare(args.sim, args.out, real=args.real, sim_version=args.sim_version,
                         real_version=args.real_version, cfg=cfg, real_samples=args.real_samples,
                         plots=not args.no_plots, progress=not args.no_progress,
                         real_sizes=args.real_sizes)
    top = ", ".join(f"{r['statistic']} {r['gap']:.3f}" for r in result["ranking"][:3] if r["gap"] is not None)
    print(f"star-vlm compare: largest gaps: {top} -> {args.out}/{COMPARE_FILE}", file=sys.stderr)
    return 0
