"""Lidar cost per camera frame against the JPEG encode of that frame, measured in the same run.

The lidar sweeps at `rig.lidar.rate_hz` (20 Hz) and the camera at `rig.camera.rate_hz` (12 Hz), so one camera frame
carries rate_lidar / rate_camera sweeps. Prints the ratio (goal: <= 1) for the numba path and the numpy reference.

    .venv/bin/python benchmarks/bench_lidar.py [--config configs/sim/highway.yaml] [--repeats 20]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from simradar.camera.render import render_frame
from simradar.config import DEFAULT_CONFIG, load_sim_config
from simradar.export.files import encode_jpeg
from simradar.generate import scene_start_us, scene_traffic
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
    print(f"{args.config}: {len(snapshot.all_boxes)} boxes, {sweeps_per_frame:.3f} sweeps per camera frame")
    print(f"JPEG encode of a {camera.width_px}x{camera.height_px} frame: {jpeg_s * 1e3:.2f} ms")
    for name, t in (("numba", sweep_s), ("numpy", numpy_s)):
        print(f"lidar ({name}): {t * 1e3:.2f} ms per sweep, {t * sweeps_per_frame * 1e3:.2f} ms per camera frame, "
              f"ratio to JPEG {t * sweeps_per_frame / jpeg_s:.2f}")


if __name__ == "__main__":
    main()
