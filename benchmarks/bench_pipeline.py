"""Keyframes per second of the STAR-Bench pipeline against the devkit's own `map_pointcloud_to_image` loop.

Measured in one run on the same export (repeats interleaved, best of each):
  devkit          nusc.explorer.map_pointcloud_to_image(radar, camera) per keyframe (pcd read + projection only)
  pipeline        batched: annotation_index + iter_batches (tables, pcds, poses, boxes, velocities; --batch-size
                  keyframes per batch) + per batch one projection, one occlusion neighbour search and one label
                  pass (radar, anno, ego)
  compute         the batched steps without loading (batches loaded beforehand)
  per_keyframe    the reference path: load_keyframe + radar_queries + anno_queries + ego_label, keyframe by keyframe
  per_keyframe_compute   the same without load_keyframe
  qa              QA records + images (focal resize, markers, JPEG) written to a temporary directory
Ratios are devkit time / each time (goal >= 20x for pipeline). With no --dataroot the script generates a small
dataset by running `simradar generate` as a program.

    python benchmarks/bench_pipeline.py [--dataroot DIR --version v1.0-sim] [--repeats 3] [--out result.json]
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from star_vlm.config import DEFAULT_CONFIG, load_bench_config
from star_vlm.data.batch_loader import annotation_index, iter_batches, load_batch
from star_vlm.data.loader import load_keyframe, ordered_samples
from star_vlm.data.tables import open_nuscenes
from star_vlm.pipeline import (
    anno_queries,
    anno_queries_batch,
    ego_label,
    ego_labels_batch,
    radar_queries,
    radar_queries_batch,
)
from star_vlm.qa.images import ImageStore
from star_vlm.qa.records import JsonlWriter, KeyframeQA


def best_of(repeats: int, fns: dict) -> dict[str, float]:
    """Smallest wall time of `repeats` calls of each function, seconds; the calls interleaved round-robin so that
    a noisy machine slows all of them alike."""
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: min(t) for name, t in times.items()}


def generate(out: Path, scenes: int, seconds: float) -> None:
    cmd = ["simradar", "generate", "--out", str(out), "--scenes", str(scenes), "--seconds", str(seconds),
           "--seed", "0", "--no-progress"]
    subprocess.run(cmd, check=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataroot", type=Path)
    parser.add_argument("--version", default="v1.0-sim")
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    parser.add_argument("--scenes", type=int, default=1)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--batch-size", type=int, default=48, help="keyframes per batch (iter_batches)")
    parser.add_argument("--out", type=Path, help="also write the result as JSON here")
    args = parser.parse_args(argv)
    cfg = load_bench_config(args.config, ["frames.at_scene_start=repeat"])

    with tempfile.TemporaryDirectory() as tmp:
        dataroot = args.dataroot
        if dataroot is None:
            dataroot = Path(tmp) / "sim"
            generate(dataroot, args.scenes, args.seconds)
        nusc = open_nuscenes(dataroot, args.version)
        pairs = [(sc, s) for sc, s in ordered_samples(nusc)
                 if cfg.radar.channel in s["data"] and cfg.projection.camera_channel in s["data"]]
        tokens = [(s["data"][cfg.radar.channel], s["data"][cfg.projection.camera_channel]) for _, s in pairs]
        n = len(pairs)

        def devkit():
            with contextlib.redirect_stdout(io.StringIO()):
                for radar, cam in tokens:
                    nusc.explorer.map_pointcloud_to_image(radar, cam)

        def per_keyframe():
            for scene, sample in pairs:
                rec = load_keyframe(nusc, scene, sample, cfg)
                radar_queries(rec, cfg), anno_queries(rec, cfg), ego_label(rec)

        records = [load_keyframe(nusc, sc, s, cfg) for sc, s in pairs]

        def per_keyframe_compute():
            for rec in records:
                radar_queries(rec, cfg), anno_queries(rec, cfg), ego_label(rec)

        def compute_batch(batch):
            return radar_queries_batch(batch, cfg), anno_queries_batch(batch, cfg), ego_labels_batch(batch)

        def pipeline():
            used = 0
            for batch, skipped in iter_batches(nusc, pairs, cfg, args.batch_size):
                compute_batch(batch)
                used += len(batch)
                if skipped:
                    raise SystemExit(f"load_batch skipped {len(skipped)} samples: {skipped[:1]}")
            if used != n:
                raise SystemExit(f"batches held {used} of {n} keyframes")

        index = annotation_index(nusc)
        batches = [b for b, _ in iter_batches(nusc, pairs, cfg, args.batch_size, index)]
        batch, _ = load_batch(nusc, pairs, cfg, index)  # all keyframes at once, for the stage timings

        def qa():
            with tempfile.TemporaryDirectory() as out:
                images, writer, counts = ImageStore(Path(out), cfg), JsonlWriter(Path(out)), Counter()
                for rec in records:
                    q = KeyframeQA(rec, "eval", cfg, images)
                    writer.write(q.radar(radar_queries(rec, cfg), counts) + q.anno(anno_queries(rec, cfg), counts)
                                 + q.ego(ego_label(rec)))
                writer.commit()

        t = best_of(args.repeats, {
            "devkit": devkit, "pipeline": pipeline, "compute": lambda: [compute_batch(b) for b in batches],
            "per_keyframe": per_keyframe, "per_keyframe_compute": per_keyframe_compute,
            "stage_annotation_index": lambda: annotation_index(nusc),
            "stage_load_all_at_once": lambda: load_batch(nusc, pairs, cfg, index),
            "stage_radar_queries_all_at_once": lambda: radar_queries_batch(batch, cfg),
            "stage_anno_queries_all_at_once": lambda: anno_queries_batch(batch, cfg),
        })
        t.update(best_of(1, {"qa": qa}))
        points = sum(len(sw.points) for rec in records for sw in rec.sweeps)
    stages = {k: v for k, v in t.items() if k.startswith("stage_")}
    t = {k: v for k, v in t.items() if not k.startswith("stage_")}
    result = {
        "keyframes": n,
        "radar_points_read": points,
        "keyframes_per_s": {k: n / v for k, v in t.items()},
        "ratio_vs_devkit": {k: t["devkit"] / v for k, v in t.items() if k != "devkit"},
        "batch_size": args.batch_size,
        "stage_ms": {k.removeprefix("stage_"): 1e3 * v for k, v in stages.items()},
        "goal_ratio": 20.0,
        "config": cfg.model_dump(mode="json"),
    }
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
