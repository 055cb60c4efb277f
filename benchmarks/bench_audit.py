"""Cost of scoring every registered radar filter in `star-vlm audit`, as a ratio measured in the same run.

Runs the audit (`star_vlm.audit.run.run_audit`: pipeline, truth, filters, metrics, plots) on each DATAROOT with
`--filters paper` and with every registered filter, alternating, and prints the median time of each (wall clock,
or CPU time), their ratio (issue 9's goal: all filters add <= 20 %, ratio <= 1.2), the median per-filter keep-mask
time of the all-filters runs (LIDAR_TOP loading counted in the first lidar filter) and what of the added time the
keep masks do not explain (the metrics and plots of more filters). `--clock cpu` times the process's CPU time
instead of the wall clock (for a shared machine: other processes' load then slows neither run; the keep-mask times
stay wall times).

    .venv/bin/python benchmarks/bench_audit.py DATAROOT [DATAROOT ...] [--repeats 3] [--set filter.name=lidar_surface]
        [--clock cpu]
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time

from star_vlm.audit.run import run_audit
from star_vlm.config import load_bench_config
from star_vlm.filters import FILTERS


CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}


def timed_audit(dataroot: str, cfg, filters: tuple[str, ...], clock=time.perf_counter) -> tuple[float, dict]:
    with tempfile.TemporaryDirectory() as out:
        t0 = clock()
        report = run_audit(dataroot, "v1.0-sim", out, cfg, filters=filters, overwrite=True)
        return clock() - t0, report["metrics"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataroots", nargs="+")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--clock", choices=tuple(CLOCKS), default="wall")
    args = parser.parse_args()
    clock = CLOCKS[args.clock]
    cfg = load_bench_config(overrides=args.overrides)
    every = tuple(FILTERS)
    print(f"configured filter: {cfg.filter.name}; {args.repeats} alternating runs each; {args.clock} clock")
    for root in args.dataroots:
        timed_audit(root, cfg, ("paper",))  # warm the file cache, imports and compiled functions
        timed_audit(root, cfg, every)
        paper, full, per_filter = [], [], {n: [] for n in every}
        for _ in range(args.repeats):
            paper.append(timed_audit(root, cfg, ("paper",), clock)[0])
            seconds, metrics = timed_audit(root, cfg, every, clock)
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
