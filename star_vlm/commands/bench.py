"""`star-vlm bench DATAROOT --version VERSION --out OUT`: the STAR-Bench QA sets of a nuScenes-format dataroot."""
from __future__ import annotations

import argparse
import os
import sys
import warnings

from star_vlm.config import DEFAULT_CONFIG, load_bench_config
from star_vlm.qa.build import SUMMARY_FILE, SkippedSampleWarning, build_bench

HELP = "build STAR-Bench QA files (qa_radar/qa_anno/qa_ego.jsonl + images) from a nuScenes-format dataroot"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataroot", help="nuScenes-format dataroot (real nuScenes or a simradar export)")
    parser.add_argument("--version", required=True, help="table folder, e.g. v1.0-mini, v1.0-trainval, v1.0-sim")
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--config", default=str(DEFAULT_CONFIG), help="bench YAML (default: %(default)s)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a config key, e.g. --set filter.paper.radius_px=40 (repeatable)")
    parser.add_argument("--overwrite", action="store_true", help="replace the QA files of a non-empty --out")
    parser.add_argument("--limit", type=int, default=None, help="use at most this many samples (quick runs)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="local worker processes, the work sharded by scene; the output does not depend on it "
                             "(default: the CPU count, %(default)s)")
    parser.add_argument("--ray", metavar="ADDRESS", default=None,
                        help="run the scene shards on a Ray cluster instead ('auto': the running cluster, 'local': "
                             "start one here with --workers CPUs; needs the 'ray' extra)")
    parser.add_argument("--materialize", action="store_true",
                        help="also write one marked keyframe JPEG per queried point (for readers other than "
                             "star-vlm; without it the arrow is drawn when star-vlm reads a record)")


SKIPS_PRINTED = 10  # skipped-sample warnings printed one by one; the rest are counted (all in bench_summary.json)


class WarningPrinter:
    """`warnings.showwarning` for the command: one line per warning, at most SKIPS_PRINTED skipped samples (real
    nuScenes skips the first keyframes of every scene, ~1,700 lines on trainval), then one line saying so."""

    def __init__(self) -> None:
        self.skips = 0

    def __call__(self, message, category, filename, lineno, file=None, line=None) -> None:
        if issubclass(category, SkippedSampleWarning):
            self.skips += 1
            if self.skips > SKIPS_PRINTED + 1:
                return
            if self.skips == SKIPS_PRINTED + 1:
                print(f"star-vlm bench: warning: more samples skipped; not printed, all listed in {SUMMARY_FILE}",
                      file=sys.stderr)
                return
        print(f"star-vlm bench: warning: {message}", file=sys.stderr)


def summary_line(summary: dict, out: str) -> str:
    """The one closing line: counts, and the files of the skipped samples (all of them in bench_summary.json)."""
    records = sum(summary["records"].values())
    line = (f"star-vlm bench: {summary['keyframes_used']} keyframes, {records} QA records, "
            f"{summary['skipped']} samples skipped")
    files = sorted({s["file"] for s in summary["skipped_samples"] if s["file"]})
    if files:
        shown = ", ".join(files[:3]) + (f" and {len(files) - 3} more" if len(files) > 3 else "")
        line += f" (files: {shown}; reasons in {SUMMARY_FILE})"
    return f"{line} -> {out}"


def main(args: argparse.Namespace) -> int:
    cfg = load_bench_config(args.config, args.set)
    with warnings.catch_warnings():
        warnings.simplefilter("always", SkippedSampleWarning)
        warnings.showwarning = WarningPrinter()
        summary = build_bench(args.dataroot, args.version, args.out, cfg, overwrite=args.overwrite,
                              limit=args.limit, progress=not args.no_progress, workers=args.workers,
                              ray_address=args.ray, materialize=args.materialize)
    print(summary_line(summary, args.out), file=sys.stderr)
    return 0
