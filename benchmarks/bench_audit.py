"""Cost of scoring every registered radar filter in `star-vlm audit`, as a ratio measured in the same run.

Runs the audit (`star_vlm.audit.run.run_audit`: pipeline, truth, filters, metrics, plots) on each DATAROOT with
`--filters paper` and with every registered filter, alternating, and prints the median wall time of each, their
ratio (issue 9's goal: all filters add <= 20 %, ratio <= 1.2), the median per-filter keep-mask time of the
all-filters runs (LIDAR_TOP loading counted in the first lidar filter) and what of the added time the keep masks
do not explain (the metrics and plots of more filters).

    .venv/bin/python benchmarks/bench_audit.py DATAROOT [DATAROOT ...] [--repeats 3] [--set filter.name=lidar_surface]
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time

from star_vlm.audit.run import run_audit
from star_vlm.config import load_bench_config
from star_vlm.filters import FILTERS


def timed_audit(dataroot: str, cfg, filters: tuple[str, ...]) -> tuple[float, dict]:
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        report = run_audit(dataroot, "v1.0-sim", out, cfg, filters=filters, overwrite=True)
        return time.perf_counter() - t0, report["metrics"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataroots", nargs="+")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    cfg = load_bench_config(overrides=args.overrides)
    every = tuple(FILTERS)
    print(f"configured filter: {cfg.filter.name}; {args.repeats} alternating runs each")
    for root in args.dataroots:
        timed_audit(root, cfg, ("paper",))  # warm the file cache and imports
        paper, full, per_filter = [], [], {n: [] for n in every}
        for _ in range(args.repeats):
            paper.append(timed_audit(root, cfg, ("paper",))[0])
            seconds, metrics = timed_audit(root, cfg, every)
            full.append(seconds)
            for n in every:
                per_filter[n].append(metrics[f"filter.{n}.seconds"])
        p, f = statistics.median(paper), statistics.median(full)
        keyframes = int(metrics["dataset.keyframes_audited_count"])
        print(f"{root} ({keyframes} keyframes): --filters paper {p:.2f} s, all filters {f:.2f} s, ratio {f / p:.3f}")
        medians = {n: statistics.median(v) for n, v in per_filter.items()}
        print("  per filter (s): " + ", ".join(f"{n} {m:.3f}" for n, m in medians.items()))
        masks = sum(m for m in medians.values() if m == m)  # the configured filter's verdict is the pipeline's: NaN
        print(f"  added {f - p:.3f} s = keep masks {masks:.3f} s + the rest {f - p - masks:.3f} s (metrics and plots "
              f"of more filters)")


if __name__ == "__main__":
    main()
