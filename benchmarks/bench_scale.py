"""Scale-out on this machine: `simradar generate` and `star-vlm bench` with 1 and 2 workers, and the merge's cost
as the scene count grows.

Measured in one run:
  generate   the whole `simradar generate --scenes S --seconds T --workers W` command, W = 1 then 2, wall and CPU
             seconds (CPU: the command and its worker processes); speed-up = wall(1) / wall(2) (goal >= 1.8x);
             the two datasets must be byte-identical (checked). From W = 1: the cost of one simulated hour on one
             core, CPU seconds x 3600 / simulated seconds (docs/SCALE.md).
  bench      `star-vlm bench DATAROOT --workers W` on the generated dataset, W = 1 then 2 (goal >= 1.7x), where
             star-vlm bench has --workers; with --bench-copies K on its scenes copied K times under new tokens
             (benchmarks/scale_tables.py: the copies read the same files), so that the per-process start-up (about
             4 s of imports) weighs as little as in a large run; the two runs' QA files must be identical (checked)
  merge      `simradar.export.dataset.assemble` (tables, tokens, chains, truth lists from the fragments) over the
             first k scenes of the generated dataset, k = 1, 2, 4, ... S, best of 3: its seconds per scene say
             how it grows (a line through the points: fixed cost + cost per scene)
The machine may be shared: the load average before and after is recorded, and each comparison runs back to back.

    python benchmarks/bench_scale.py [--scenes 4] [--seconds 3] [--bench-copies 1] [--config CFG] [--out result.json]
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import simradar
from scale_tables import replicate_scenes  # a sibling script (benchmarks/ is on sys.path when run)
from simradar.config import DEFAULT_CONFIG, load_sim_config
from simradar.export.dataset import assemble

BENCH_SCHEMA_VERSION = 1
GOAL_GENERATE_SPEEDUP = 1.8
GOAL_BENCH_SPEEDUP = 1.7


def _process_tree_cpu_s(root_pid: int, last: dict[int, float]) -> None:
    """Update `last` with the CPU seconds (own user + system) of `root_pid` and every process below it."""
    parent, cpu = {}, {}
    tick = os.sysconf("SC_CLK_TCK")
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        pid = int(stat.parent.name)
        parent[pid], cpu[pid] = int(fields[1]), (int(fields[11]) + int(fields[12])) / tick
    for pid, seconds in cpu.items():
        p = pid
        while p > 1 and p != root_pid:
            p = parent.get(p, 0)
        if p == root_pid:
            last[pid] = max(last.get(pid, 0.0), seconds)


def _run(cmd: list[str]) -> dict:
    """Wall and CPU seconds of one command: CPU summed over the command and every process below it (the pool's
    workers hang under a fork server that nobody waits for, so getrusage would miss them), sampled every 50 ms
    from /proc (each process's last 50 ms may be missed)."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    last: dict[int, float] = {}
    while proc.poll() is None:
        _process_tree_cpu_s(proc.pid, last)
        time.sleep(0.05)
    wall = time.perf_counter() - start
    err = proc.stderr.read()
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{err[-2000:]}")
    return {"wall_s": wall, "cpu_s": sum(last.values())}


def _digest(root: Path) -> str:
    h = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def generate_runs(config: Path, scenes: int, seconds: float, work: Path) -> dict:
    out = {}
    for workers in (1, 2):
        root = work / f"sim-w{workers}"
        cmd = [sys.executable, "-m", "simradar.cli", "generate", "--config", str(config), "--out", str(root),
               "--scenes", str(scenes), "--seconds", str(seconds), "--workers", str(workers), "--no-progress"]
        out[workers] = _run(cmd) | {"digest": _digest(root)}
    if out[1]["digest"] != out[2]["digest"]:
        raise SystemExit("1 and 2 workers wrote different datasets")
    simulated_s = scenes * seconds
    return {
        "scenes": scenes,
        "scene_seconds": seconds,
        "workers_1": out[1],
        "workers_2": out[2],
        "speedup": out[1]["wall_s"] / out[2]["wall_s"],
        "cpu_overhead_2_workers": out[2]["cpu_s"] / out[1]["cpu_s"],
        "core_hours_per_simulated_hour": out[1]["cpu_s"] / simulated_s,
        "wall_hours_per_simulated_hour_1_worker": out[1]["wall_s"] / simulated_s,
        "identical": True,
    }


def _bench_has_workers() -> bool:
    done = subprocess.run([sys.executable, "-m", "star_vlm.cli", "bench", "--help"], capture_output=True, text=True)
    return done.returncode == 0 and "--workers" in done.stdout


def bench_runs(dataroot: Path, work: Path) -> dict | None:
    if not _bench_has_workers():
        return None
    out = {}
    for workers in (1, 2):
        cmd = [sys.executable, "-m", "star_vlm.cli", "bench", str(dataroot), "--version", "v1.0-sim", "--out",
               str(work / f"bench-w{workers}"), "--workers", str(workers), "--no-progress"]
        out[workers] = _run(cmd)
    qa = [{p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted((work / f"bench-w{w}").glob("*.jsonl"))}
          for w in (1, 2)]
    if qa[0] != qa[1]:
        raise SystemExit("bench_scale: star-vlm bench wrote different QA files with 1 and 2 workers")
    return {"workers_1": out[1], "workers_2": out[2], "speedup": out[1]["wall_s"] / out[2]["wall_s"],
            "identical": True}


def merge_scaling(dataroot: Path, config_path: Path, scenes: int, seconds: float, work: Path) -> dict:
    """assemble() over the first k scenes (a copy of the dataset, so its tables are rewritten freely)."""
    root = work / "merge"
    shutil.copytree(dataroot, root)
    config = load_sim_config(config_path, [f"scenes={scenes}", f"scene_seconds={seconds}"])
    counts = sorted({k for k in (1, 2, 4, 8, 16, 32, 64) if k < scenes} | {scenes})
    points = []
    for k in counts:
        best = float("inf")
        for _ in range(3):
            start = time.perf_counter()
            assemble(root, config, k)
            best = min(best, time.perf_counter() - start)
        points.append({"scenes": k, "seconds": best})
    k = np.array([p["scenes"] for p in points], float)
    s = np.array([p["seconds"] for p in points])
    slope, intercept = np.polyfit(k, s, 1) if len(k) > 1 else (s[0], 0.0)
    return {"points": points, "seconds_per_scene": float(slope), "fixed_seconds": float(intercept),
            "seconds_per_simulated_hour": float(slope) * 3600.0 / seconds}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG, help="sim YAML (default: %(default)s)")
    parser.add_argument("--scenes", type=int, default=4, help="scenes per generate run (even: 2 workers share)")
    parser.add_argument("--seconds", type=float, default=3.0, help="scene length, s")
    parser.add_argument("--no-bench", action="store_true", help="skip the star-vlm bench runs")
    parser.add_argument("--bench-copies", type=int, default=1,
                        help="bench the generated scenes copied this many times (new tokens, the same files)")
    parser.add_argument("--out", type=Path, help="also write the result as JSON here")
    args = parser.parse_args(argv)

    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        generate = generate_runs(args.config, args.scenes, args.seconds, work)
        bench_root = work / "sim-w1"
        if args.bench_copies > 1 and not args.no_bench:
            bench_root = replicate_scenes(bench_root, "v1.0-sim", work / "bench-root", args.bench_copies)
        bench = None if args.no_bench else bench_runs(bench_root, work)
        merge = merge_scaling(work / "sim-w1", args.config, args.scenes, args.seconds, work)
    result = {
        "benchmark": "bench_scale",
        "schema_version": BENCH_SCHEMA_VERSION,
        "package_version": simradar.__version__,
        "config_file": str(args.config),
        "cpus": os.cpu_count(),
        "load_average_before": list(load_before),
        "load_average_after": list(os.getloadavg()),
        "generate": generate,
        "bench_copies": args.bench_copies,
        "bench": bench,
        "merge": merge,
    }
    g = generate
    print(f"load average before {load_before[0]:.2f}, after {result['load_average_after'][0]:.2f} "
          f"({result['cpus']} CPUs)")
    print(f"generate {g['scenes']} x {g['scene_seconds']:g} s: 1 worker {g['workers_1']['wall_s']:.1f} s wall "
          f"({g['workers_1']['cpu_s']:.1f} s CPU), 2 workers {g['workers_2']['wall_s']:.1f} s wall "
          f"({g['workers_2']['cpu_s']:.1f} s CPU): speed-up {g['speedup']:.2f}x (goal >= {GOAL_GENERATE_SPEEDUP}x): "
          f"{'met' if g['speedup'] >= GOAL_GENERATE_SPEEDUP else 'NOT met'}; byte-identical outputs")
    print(f"one simulated hour costs {g['core_hours_per_simulated_hour']:.1f} core-hours (CPU of the 1-worker run)")
    if bench is not None:
        print(f"star-vlm bench ({args.bench_copies} x the scenes): 1 worker {bench['workers_1']['wall_s']:.1f} s, "
              f"2 workers "
              f"{bench['workers_2']['wall_s']:.1f} s: speed-up {bench['speedup']:.2f}x (goal >= "
              f"{GOAL_BENCH_SPEEDUP}x): {'met' if bench['speedup'] >= GOAL_BENCH_SPEEDUP else 'NOT met'}")
    points = ", ".join(f"{p['scenes']}: {1e3 * p['seconds']:.0f} ms" for p in merge["points"])
    print(f"merge (scenes: best of 3) {points}; {1e3 * merge['seconds_per_scene']:.1f} ms per scene + "
          f"{1e3 * merge['fixed_seconds']:.0f} ms fixed = {merge['seconds_per_simulated_hour']:.1f} s per simulated "
          "hour")
    if args.out:
        args.out.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
