"""`star-vlm audit DATAROOT --version v1.0-sim --out OUT`: the pipeline held against a simulated dataset's truth."""
from __future__ import annotations

import argparse
import sys

from star_vlm.audit.run import AUDIT_FILE, run_audit
from star_vlm.config import DEFAULT_CONFIG, load_bench_config

HELP = "audit the STAR-Bench pipeline (occlusion filter, labels, projection) against simulator truth -> audit.json"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataroot", help="a simradar export (nuScenes layout with a truth/ folder)")
    parser.add_argument("--version", default="v1.0-sim", help="table folder (default: %(default)s)")
    parser.add_argument("--out", required=True, help="output directory for audit.json and the PNG plots")
    parser.add_argument("--config", default=str(DEFAULT_CONFIG), help="bench YAML (default: %(default)s)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a bench config key, e.g. --set occlusion.radius_px=40 (repeatable)")


def main(args: argparse.Namespace) -> int:
    cfg = load_bench_config(args.config, args.set)
    report = run_audit(args.dataroot, args.version, args.out, cfg)
    m = report["metrics"]

    def fmt(key: str) -> str:
        return "n/a" if m[key] is None else f"{m[key]:.3f}"

    print(f"star-vlm audit: {int(m['dataset.keyframes_audited_count'])} keyframes; filter F1 {fmt('filter.paper.f1')} "
          f"(P {fmt('filter.paper.precision')}, R {fmt('filter.paper.recall')}); radar v_r MAE "
          f"{fmt('radar_labels.radial_velocity_mae_mps')} m/s -> {args.out}/{AUDIT_FILE}", file=sys.stderr)
    return 0
