"""STAR-Bench throughput on a nuScenes-sized table set (34k keyframes by default), against the devkit's own loop.

The table set is a small dataroot's scenes copied under new tokens (benchmarks/scale_tables.py: the images and
pcds are shared, the tables have paper scale). Measured in one run on that table set:

  tables        NuScenes(...) opening the tables (the same devkit call on both sides; reported, not in the ratio),
                and the annotation index (box velocities, per-sample annotation order of the whole table, once per
                dataroot) with the token -> record dicts of sample_data, ego_pose and calibrated_sensor
                (tables.token_records, once per dataroot): reported, and their share per keyframe of the table set
                in `..._index_amortised`
  devkit        per keyframe, the devkit's own radar-to-camera call, nusc.explorer.map_pointcloud_to_image(radar,
                camera): 6 table look-ups, RadarPointCloud.from_file (header parse, decode, the default radar filter),
                PIL Image.open of the JPEG (header read), radar -> ego -> global -> ego -> camera with pyquaternion,
                view_points and the in-image mask. Loading is included; it does less than the pipeline (no temporal
                frames, no boxes, no occlusion or IoU filter, no labels, no ego velocity)
  pipeline      run_pipeline: batches of whole scenes (pipeline_run.BATCH_KEYFRAMES), load_batch (table walk with
                K camera frames checked against folder listings, pcds read and decoded per batch, poses and
                calibrations, annotations and their velocities from the index), projection, occlusion filter, boxes
                and IoU filter, radar/anno/ego labels and the keyframe metadata as columns (KeyframeMetas)
  pipeline_read the same run and every keyframe's KeyframeMeta read from it (CameraFrames, paths, instances),
                as the QA writer reads them
  bench         the whole `star-vlm bench --workers W` command as a subprocess (interpreter, tables, pipeline,
                QA records, images), at --slice and 2 x --slice keyframes; a line through both gives its fixed
                cost and its cost per keyframe, and so the estimate for every keyframe of the table set

devkit and pipeline run on the same --slice keyframes (best of --repeats, interleaved), wall and CPU time (both are
single-threaded; on a shared machine the CPU ratio is the steadier); their ratio is the goal >= 20x. The bench's
goal is >= 19 keyframes/s over the whole command at 34k keyframes (30 minutes). The bench's CPU seconds are measured
too: CPU time per keyframe / workers is the wall time on free cores (the fixed part, tables and index, runs in one
process).

Measured 2026-12-15 22:25-22:43 UTC on this 2-core machine shared with other sessions (load average 2.9-6.9), the
2-scene x 12 s urban export (`simradar generate --config configs/sim/urban.yaml --scenes 2 --seconds 12 --seed 0`)
copied to 34,032 keyframes, --slice 300 (287 keyframes used), --repeats 3, the script of HEAD 5ecffd9 and of this
change run back to back in both orders: pipeline CPU per keyframe 145 / 158 us before (6.7x / 7.1x the devkit's
978 / 1,118 us), 99 / 113 us after (10.2x / 9.7x of 1,011 / 1,093 us); with every KeyframeMeta read 108 / 128 us
(9.3x / 8.6x). Goal 20x: NOT met (~50 us). Where the time goes and what 20x needs: docs/SCALE.md.

    python benchmarks/bench_pipeline.py --dataroot DIR [--version v1.0-sim] [--keyframes 34000] [--slice 400]
        [--workers 2] [--out result.json]
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from scale_tables import replicate_scenes

from star_vlm.config import DEFAULT_CONFIG, load_bench_config
from star_vlm.data.batch_loader import annotation_index
from star_vlm.data.loader import ordered_samples
from star_vlm.data.tables import open_nuscenes, token_records
from star_vlm.pipeline_run import run_pipeline


def best_of(repeats: int, fns: dict) -> tuple[dict[str, float], dict[str, float]]:
    """Smallest wall time and smallest CPU time (this process) of `repeats` calls of each function, the calls
    interleaved round-robin. Both sides are single-threaded: on a shared machine the CPU time is the steadier one."""
    wall: dict[str, list[float]] = {name: [] for name in fns}
    cpu: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            fn()
            wall[name].append(time.perf_counter() - start)
            cpu[name].append(time.process_time() - start_cpu)
    return {name: min(t) for name, t in wall.items()}, {name: min(t) for name, t in cpu.items()}


def bench_command(root: Path, version: str, config: Path, limit: int, workers: int,
                  out: Path) -> tuple[float, float, int]:
    """Wall seconds and CPU seconds (the command and its workers) of the whole `star-vlm bench` command, and the
    bytes it wrote. CPU time is what a shared machine cannot hide: on W free cores the wall time tends to CPU / W."""
    cmd = [sys.executable, "-m", "star_vlm.cli", "bench", str(root), "--version", version, "--out", str(out),
           "--config", str(config), "--limit", str(limit), "--workers", str(workers), "--no-progress", "--overwrite"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL)
    seconds = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return seconds, cpu_s, sum(p.stat().st_size for p in out.rglob("*") if p.is_file())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataroot", type=Path, required=True, help="a small dataroot to copy (e.g. a sim export)")
    parser.add_argument("--version", default="v1.0-sim")
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    parser.add_argument("--keyframes", type=int, default=34_000, help="keyframes of the table set (paper: 34k)")
    parser.add_argument("--slice", type=int, default=400, help="keyframes timed per measurement")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, help="also write the result as JSON here")
    args = parser.parse_args(argv)
    cfg = load_bench_config(args.config)

    with tempfile.TemporaryDirectory() as tmp:
        source = open_nuscenes(args.dataroot, args.version)
        copies = math.ceil(args.keyframes / len(source.sample))
        root = replicate_scenes(args.dataroot, args.version, Path(tmp) / "root", copies)
        start = time.perf_counter()
        nusc = open_nuscenes(root, args.version)
        tables_s = time.perf_counter() - start
        pairs = ordered_samples(nusc)[:args.slice]
        tokens = [(s["data"][cfg.radar.channel], s["data"][cfg.projection.camera_channel]) for _, s in pairs]

        def devkit():
            with contextlib.redirect_stdout(io.StringIO()):
                for radar, cam in tokens:
                    nusc.explorer.map_pointcloud_to_image(radar, cam)

        start = time.perf_counter()
        index = annotation_index(nusc)  # once per dataroot, like the tables
        index_s = time.perf_counter() - start
        start = time.perf_counter()
        for table in ("sample_data", "ego_pose", "calibrated_sensor"):  # the token -> record dicts, once too
            token_records(nusc, table)
        records_s = time.perf_counter() - start

        def pipeline():
            run_pipeline(root, args.version, cfg, nusc=nusc, pairs=pairs, index=index)

        def pipeline_read():  # and every keyframe's KeyframeMeta built, as the QA writer reads them
            for _ in run_pipeline(root, args.version, cfg, nusc=nusc, pairs=pairs, index=index).keyframes:
                pass

        load_ratio = os.getloadavg()[0]
        t, cpu = best_of(args.repeats, {"devkit": devkit, "pipeline": pipeline, "pipeline_read": pipeline_read})
        n_used = len(run_pipeline(root, args.version, cfg, nusc=nusc, pairs=pairs, index=index))
        total = len(nusc.sample)
        del nusc
        load_before = os.getloadavg()[0]
        (t1, cpu1, bytes1), (t2, cpu2, bytes2) = (bench_command(root, args.version, args.config, n, args.workers,
                                                    Path(tmp) / f"bench_{n}") for n in (args.slice, 2 * args.slice))
    per_keyframe_s = (t2 - t1) / args.slice
    fixed_s = t1 - args.slice * per_keyframe_s
    whole_s = fixed_s + total * per_keyframe_s
    cpu_per_keyframe_s = (cpu2 - cpu1) / args.slice
    cpu_fixed_s = cpu1 - args.slice * cpu_per_keyframe_s
    free_cores_s = cpu_fixed_s + total * cpu_per_keyframe_s / args.workers  # fixed part: one process (tables)
    result = {
        "table_set": {"keyframes": total, "copies_of_source": copies, "source": str(args.dataroot),
                      "tables_open_s": round(tables_s, 2), "annotation_index_s": round(index_s, 2),
                      "token_records_s": round(records_s, 2)},
        "slice_keyframes": args.slice, "slice_keyframes_used": n_used,
        "devkit_keyframes_per_s": args.slice / t["devkit"],
        "pipeline_keyframes_per_s": args.slice / t["pipeline"],
        "pipeline_ratio_vs_devkit": t["devkit"] / t["pipeline"], "goal_ratio": 20.0,
        "cpu_us_per_keyframe": {name: 1e6 * c / args.slice for name, c in cpu.items()},
        "pipeline_cpu_ratio_vs_devkit": cpu["devkit"] / cpu["pipeline"],
        "pipeline_read_cpu_ratio_vs_devkit": cpu["devkit"] / cpu["pipeline_read"],
        # the annotation index and the token -> record dicts are pipeline-only work done once per dataroot: their
        # share of every keyframe
        "pipeline_ratio_vs_devkit_index_amortised": t["devkit"] / (t["pipeline"]
                                                                   + (index_s + records_s) * args.slice / total),
        "load_average_1min_ratio": {"before": load_ratio, "after": os.getloadavg()[0]},
        "bench_command": {"workers": args.workers, "seconds": {str(args.slice): round(t1, 2),
                                                               str(2 * args.slice): round(t2, 2)},
                          "fixed_s": round(fixed_s, 2), "per_keyframe_ms": round(1e3 * per_keyframe_s, 2),
                          "bytes_per_keyframe": (bytes2 - bytes1) / args.slice,
                          "whole_table_set_estimate_s": round(whole_s, 1),
                          "whole_table_set_keyframes_per_s": total / whole_s, "goal_keyframes_per_s": 19.0,
                          "cpu_s": {str(args.slice): round(cpu1, 2), str(2 * args.slice): round(cpu2, 2)},
                          "cpu_fixed_s": round(cpu_fixed_s, 2), "cpu_per_keyframe_ms": round(1e3 * cpu_per_keyframe_s, 2),
                          "whole_table_set_on_free_cores_estimate_s": round(free_cores_s, 1),
                          "whole_table_set_on_free_cores_keyframes_per_s": total / free_cores_s,
                          "load_average_1min": {"before": load_before, "after": os.getloadavg()[0]}},
        "config": cfg.model_dump(mode="json"),
    }
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
