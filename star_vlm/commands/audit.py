"""`star-vlm audit DATAROOT --version v1.0-sim --out OUT`: the pipeline held against a simulated dataset's truth."""
from __future__ import annotations

import argparse
import sys

from star_vlm.audit.run import AUDIT_FILE, run_audit
from star_vlm.config import DEFAULT_CONFIG, load_bench_config
from star_vlm.filters import FILTERS

HELP = "audit the STAR-Bench pipeline (occlusion filters, labels, projection) against simulator truth -> audit.json"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataroot", help="a simradar export (nuScenes layout with a truth/ folder)")
    parser.add_argument("--version", default="v1.0-sim", help="table folder (default: %(default)s)")
    parser.add_argument("--out", required=True, help="output directory for audit.json and the PNG plots")
    parser.add_argument("--config", default=str(DEFAULT_CONFIG), help="bench YAML (default: %(default)s)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a bench config key, e.g. --set filter.name=boxes (repeatable)")
    parser.add_argument("--filters", default=",".join(FILTERS), metavar="NAMES",
                        help="comma-separated filters to score side by side (default: all registered: %(default)s)")
    parser.add_argument("--overwrite", action="store_true", help="replace the audit files of a non-empty --out")


def main(args: argparse.Namespace) -> int:
    cfg = load_bench_config(args.config, args.set)
    names = tuple(n.strip() for n in args.filters.split(",") if n.strip())
    report = run_audit(args.dataroot, args.version, args.out, cfg, names, overwrite=args.overwrite)
    m = report["metrics"]

    def fmt(key: str) -> str:
        return "n/a" if m.get(key) is None else f"{m[key]:.3f}"

    print(f"star-vlm audit: {int(m['dataset.keyframes_audited_count'])} keyframes; filter '{report['filter_name']}' "
          f"F1 {fmt('filter.configured.f1')} (P {fmt('filter.configured.precision')}, R "
          f"{fmt('filter.configured.recall')}); radar v_r MAE {fmt('radar_labels.radial_velocity_mae_mps')} m/s "
          f"-> {args.out}/{AUDIT_FILE}", file=sys.stderr)
    for name in report["filters_scored"]:
        print(f"  {name:17s} P {fmt(f'filter.{name}.precision')}  R {fmt(f'filter.{name}.recall')}  "
              f"F1 {fmt(f'filter.{name}.f1')}", file=sys.stderr)
    return 0
