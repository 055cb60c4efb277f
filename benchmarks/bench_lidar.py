"""Lidar cost per camera frame against the JPEG encode of that frame, measured in the same run.

The lidar sweeps at `rig.lidar.rate_hz` (20 Hz) and the camera at `rig.camera.rate_hz` (12 Hz), so one camera frame
carries rate_lidar / rate_camera sweeps. Prints the ratio (goal: <= 1, writing included) for the numba path and the
numpy reference, and the cost of writing a sweep (`SceneWriter.lidar_sweep`: .pcd.bin, truth .npz, rows) into a
temp folder. Best of --repeats, in wall seconds (benchmarks/bench_generate.py gives the in-run CPU-time figure).

    .venv/bin/python benchmarks/bench_lidar.py [--config configs/sim/highway.yaml] [--repeats 20]
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from simradar.camera.render import render_frame
from simradar.config import DEFAULT_CONFIG, load_sim_config
from simradar.export.dataset import InstanceRegistry
from simradar.export.files import encode_jpeg
from simradar.export.scene_writer import SceneWriter
from simradar.generate import scene_plan, scene_start_us, scene_traffic
from simradar.lidar.model import simulate_sweep


def best_time_s(fn, repeats: int) -> float:
    """Fastest of `repeats` calls (the least disturbed by other load on the machine)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(DEFAULT_CONFIG))
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    config = load_sim_config(args.config)
    traffic = scene_traffic(config, 0)
    snapshot = traffic.snapshot(scene_start_us(config, 0) + 3_000_000)
    index = {b: i + 1 for i, b in enumerate(snapshot.all_boxes.ids)}
    frame = render_frame(snapshot, config.rig.camera, np.random.default_rng(0), index)
    lidar, camera = config.rig.lidar, config.rig.camera
    sweeps_per_frame = lidar.rate_hz / camera.rate_hz
    rng = np.random.default_rng(0)
    simulate_sweep(snapshot, lidar, rng)  # compiles the numba kernel (cached on disk afterwards)
    jpeg_s = best_time_s(lambda: encode_jpeg(frame.rgb, config.export.jpeg_quality), args.repeats)
    sweep_s = best_time_s(lambda: simulate_sweep(snapshot, lidar, rng), args.repeats)
    numpy_s = best_time_s(lambda: simulate_sweep(snapshot, lidar, rng, use_numba=False), args.repeats)
    sweep = simulate_sweep(snapshot, lidar, rng)
    with tempfile.TemporaryDirectory() as tmp:  # a folder per repeat: new files, as in a run (not overwrites)
        plan = scene_plan(config, 0)
        writers = iter([SceneWriter(Path(tmp) / str(i), config, 0, plan, InstanceRegistry())
                        for i in range(args.repeats)])
        write_s = best_time_s(lambda: next(writers).lidar_sweep(1, snapshot, sweep), args.repeats)  # 1: not a key
    print(f"{args.config}: {len(snapshot.all_boxes)} boxes, {sweeps_per_frame:.3f} sweeps per camera frame")
    print(f"JPEG encode of a {camera.width_px}x{camera.height_px} frame: {jpeg_s * 1e3:.2f} ms")
    print(f"writing one sweep ({len(sweep.points)} points): {write_s * 1e3:.2f} ms, "
          f"{write_s * sweeps_per_frame / jpeg_s:.2f}x JPEG per camera frame")
    for name, t in (("numba", sweep_s), ("numpy", numpy_s)):
        print(f"lidar ({name}): {t * 1e3:.2f} ms per sweep, {t * sweeps_per_frame * 1e3:.2f} ms per camera frame, "
              f"ratio to JPEG {t * sweeps_per_frame / jpeg_s:.2f}, with writing "
              f"{(t + write_s) * sweeps_per_frame / jpeg_s:.2f}")


if __name__ == "__main__":
    main()
