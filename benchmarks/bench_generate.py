"""Cost of `simradar generate` per camera frame, stage by stage, as ratios to the JPEG encoding of the same frame.

One scene is generated exactly as `simradar.generate.generate_scene` does it (same plan, traffic, random streams,
renderer, radar and SceneWriter); the functions the generator calls are wrapped with timers, and right after each
rendered frame `cv2.imencode` encodes that frame as JPEG (the yardstick, interleaved with the work it measures).
Stages:
  traffic        TrafficSimulation.snapshot at every camera and radar timestamp
  render         render_frame minus the z-buffer pass: background, road and marking masks, face colours,
                 depth inversion, exposure and sensor noise
  depth/instance the z-buffer pass (visible_faces + face_polygons + rasterise). It fills depth, instance AND the
                 boxes' RGB in one pass: these cannot be separated, so the box shading is counted here
  radar          simulate_sweep
  truth          radar `visible` truth (radar_points_visible), box visibility fractions, truth arrays, instance ids
  writing        JPEG (cvtColor + imencode), depth and instance PNGs, pcd, npz, file I/O, table rows and fragment
  lidar          the lidar sweeps (simradar.lidar simulate_sweep), only in the run with the rig's lidar enabled
Each stage is summed over the frames of a camera-frame window (a camera frame and the radar sweeps after it up to
the next frame) and divided by that frame's JPEG time; the table gives the median over windows and the ratio of
totals (total stage time / total JPEG time: the amortised cost). The goal is sensor work (render + depth/instance
+ radar + truth) <= 2x JPEG. Beside the table, all in the same run and against the same JPEG yardstick:
  - the truth PNGs also written by OpenCV's libpng at its fastest settings (the writer before the zlib-ng one);
  - every other scenario given by --scenarios (default: configs/sim/urban.yaml where it exists), its cost per
    camera frame and its ratio to the first scenario's (issue 8: urban within 1.5x of highway);
  - the lidar per camera frame with the rig's lidar enabled (where the rig has a lidar section; issue 9: <= 1x):
    simulate_sweep, the sweep's own snapshot (timed again at the same time: the traffic steps a snapshot crosses
    are paid by whichever event comes first, with or without the lidar) and writing its files and rows;
  - the whole `simradar generate` process of one --process-seconds scene per camera frame, in CPU seconds (the
    wall time too), interpreter start-up (`python -c pass`) taken off (goal <= 6x), the shares of the imports and
    of numba's start-up, and the same for the first process on a machine (camera constants not yet on disk).
Stages and yardstick are timed in the process's CPU seconds (`--clock cpu`, the default; OpenCV's worker threads
included), so that the other processes of a shared machine do not inflate whatever they interrupt; `--clock wall`
times them in wall seconds as before.
Peak memory is measured in fresh processes running `generate()` on a short and a long episode (tracemalloc peak
and ru_maxrss) to show that it does not grow with the episode length.

    python benchmarks/bench_generate.py [--config CFG] [--seconds 10] [--frames N] [--memory-seconds 5 30]
                                        [--scenarios URBAN.yaml ...] [--process-seconds 8] [--clock cpu|wall]
                                        [--out result.json]
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections import defaultdict
from pathlib import Path

import cv2
import numpy as np

import simradar
from simradar.config import RigConfig
from simradar.camera import render as camera_render
from simradar.config import DEFAULT_CONFIG, SimConfig, load_sim_config
from simradar.export import scene_writer
from simradar.export.dataset import InstanceRegistry
from simradar.export.scene_writer import SceneWriter
from simradar.export.truth import depth_png
from simradar.generate import STREAM_CAMERA, STREAM_RADAR, generate, scene_plan, scene_start_us, stream
from simradar.radar.model import simulate_sweep
from simradar.traffic.simulation import TrafficSimulation

BENCH_SCHEMA_VERSION = 3
GOAL_SENSOR_RATIO = 2.0
GOAL_PROCESS_RATIO = 6.0  # whole `simradar generate` process per camera frame, start-up excluded
GOAL_URBAN_RATIO = 1.5  # urban cost per camera frame / highway's (issue 8)
GOAL_LIDAR_RATIO = 1.0  # lidar per camera frame (issue 9)
URBAN_CONFIG = Path(__file__).resolve().parent.parent / "configs" / "sim" / "urban.yaml"
HAS_LIDAR = "lidar" in RigConfig.model_fields
# The truth PNG writer before this one: OpenCV's libpng, zlib level 1, RLE strategy, SUB filter.
OPENCV_PNG = [cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_STRATEGY, cv2.IMWRITE_PNG_STRATEGY_RLE,
              cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_SUB]
# (module, function name, stage) of every timed function the generator calls.
WRAPPED = (
    (camera_render, "visible_faces", "depth_instance"),
    (camera_render, "face_polygons", "depth_instance"),
    (camera_render, "rasterise", "depth_instance"),
    (scene_writer, "radar_points_visible", "truth"),
    (scene_writer, "box_visible_fractions", "truth"),
    (scene_writer, "radar_truth_arrays", "truth"),
    (scene_writer, "encode_jpeg", "write_jpeg"),
    (scene_writer, "depth_png", "write_png"),
    (scene_writer, "encode_png", "write_png"),
    (scene_writer, "encode_pcd", "write_pcd"),
    (scene_writer, "npz_bytes", "write_npz"),
    (scene_writer, "write_bytes_atomic", "write_io"),
)
SENSOR_STAGES = ("render", "depth_instance", "radar", "truth")
WRITE_STAGES = ("write_jpeg", "write_png", "write_pcd", "write_npz", "write_io", "write_tables")
STAGES = ("traffic", *SENSOR_STAGES, *WRITE_STAGES, "lidar")
# The clock of the stage timers and the JPEG yardstick (--clock): CPU seconds of the process by default, so that
# other processes' turns on a shared machine are not counted (wall time counts them in whatever it measures).
CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}
clock = CLOCKS["cpu"]


class StageClock:
    """Seconds spent per stage since the last `take()`, fed by wrapped functions and explicit `timed` blocks."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)

    def wrap(self, stage: str, fn):
        def timed(*args, **kwargs):
            start = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[stage] += clock() - start

        return timed

    @contextlib.contextmanager
    def timed(self, stage: str):
        start = clock()
        try:
            yield
        finally:
            self.seconds[stage] += clock() - start

    def take(self) -> dict[str, float]:
        out = dict(self.seconds)
        self.seconds.clear()
        return out


@contextlib.contextmanager
def instrumented(stage_clock: StageClock):
    """Replace the WRAPPED functions by timed ones for the duration of the block."""
    originals = [(module, name, getattr(module, name)) for module, name, _ in WRAPPED]
    try:
        for (module, name, stage), (_, _, fn) in zip(WRAPPED, originals):
            setattr(module, name, stage_clock.wrap(stage, fn))
        yield
    finally:
        for module, name, fn in originals:
            setattr(module, name, fn)


def _window_stages(inner: dict[str, float], outer: dict[str, float]) -> dict[str, float]:
    """Stage seconds of one event from the wrapped parts (`inner`) and the timed calls around them (`outer`)."""
    out = {s: inner.get(s, 0.0) for s in STAGES}
    out["traffic"] = outer.get("traffic", 0.0)
    out["radar"] = outer.get("radar", 0.0)
    out["lidar"] = outer.get("lidar", 0.0)
    out["render"] = outer.get("render_frame", 0.0) - inner.get("depth_instance", 0.0)
    out["truth"] += outer.get("instance_index", 0.0)
    inner_write = sum(inner.get(s, 0.0) for s in ("truth", *WRITE_STAGES))
    out["write_tables"] = outer.get("writer", 0.0) - inner_write  # rows, ego motion, held frames: the rest
    return out


def time_scene(config: SimConfig, root: Path, max_frames: int | None) -> tuple[list[dict], list[float], dict]:
    """Generate scene 0 into `root` with timers: per camera-frame window the stage seconds, and the JPEG seconds.

    Also times, per camera frame and outside the stages, the same two truth maps through OpenCV's PNG writer
    (counts["opencv_png_s"], one entry per frame)."""
    plan = scene_plan(config, 0)
    traffic = TrafficSimulation(config.traffic, config.seed, scene_start_us(config, 0), scene_index=0,
                                duration_s=config.scene_seconds)
    writer = SceneWriter(root, config, 0, plan, InstanceRegistry())
    camera_rng, radar_rng = stream(config, 0, STREAM_CAMERA), stream(config, 0, STREAM_RADAR)
    inner, outer = StageClock(), StageClock()
    windows: list[dict[str, float]] = []
    jpeg_s: list[float] = []
    counts = {"camera_frames": 0, "radar_sweeps": 0, "radar_points": 0, "boxes": 0, "lidar_sweeps": 0}
    # Per camera-frame window, beside the stages: a lidar sweep's own snapshot (the same time again: the
    # interpolation only, as the traffic steps it crosses are paid by whichever event comes first) and its writing.
    lidar_snapshot_s: list[float] = []
    lidar_write_s: list[float] = []
    opencv_png_s: list[float] = []
    if HAS_LIDAR and config.rig.lidar.enabled:
        from simradar.generate import STREAM_LIDAR
        from simradar.lidar.model import simulate_sweep as simulate_lidar_sweep

        lidar_rng = stream(config, 0, STREAM_LIDAR)
    quality = [cv2.IMWRITE_JPEG_QUALITY, int(config.export.jpeg_quality)]
    loop_start = clock()
    with instrumented(inner):
        for timestamp_us, sensor, index in plan.events():
            if sensor == "camera" and max_frames is not None and counts["camera_frames"] >= max_frames:
                break
            with outer.timed("traffic"):
                snapshot = traffic.snapshot(timestamp_us)
            if sensor == "camera":
                with outer.timed("instance_index"):
                    instance_index = writer.instance_index(snapshot)
                with outer.timed("render_frame"):
                    frame = camera_render.render_frame(snapshot, config.rig.camera, camera_rng, instance_index)
                bgr = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR)
                start = clock()
                ok, _ = cv2.imencode(".jpg", bgr, quality)
                jpeg_s.append(clock() - start)
                if not ok:
                    raise RuntimeError("JPEG encoding failed")
                opencv_png_s.append(_opencv_png_seconds(frame))
                with outer.timed("writer"):
                    writer.camera_frame(index, snapshot, frame)
                counts["camera_frames"] += 1
                counts["boxes"] += len(snapshot.all_boxes)
                windows.append(_window_stages(inner.take(), outer.take()))
                lidar_snapshot_s.append(0.0)
                lidar_write_s.append(0.0)
            elif sensor == "lidar":
                with outer.timed("lidar"):
                    lidar_sweep = simulate_lidar_sweep(snapshot, config.rig.lidar, lidar_rng)
                start = clock()
                traffic.snapshot(timestamp_us)
                snapshot_s = clock() - start
                start = clock()
                with outer.timed("writer"):
                    writer.lidar_sweep(index, snapshot, lidar_sweep)
                if windows:
                    lidar_snapshot_s[-1] += snapshot_s
                    lidar_write_s[-1] += clock() - start
                counts["lidar_sweeps"] += 1
                if windows:
                    stages = _window_stages(inner.take(), outer.take())
                    windows[-1] = {s: windows[-1][s] + stages[s] for s in STAGES}
                else:
                    inner.take(), outer.take()
            else:
                with outer.timed("radar"):
                    sweep = simulate_sweep(snapshot, config.rig.radar, radar_rng)
                with outer.timed("writer"):
                    writer.radar_sweep(index, snapshot, sweep)
                counts["radar_sweeps"] += 1
                counts["radar_points"] += len(sweep)
                if windows:  # sweeps before the first frame are left out (no JPEG to compare with)
                    stages = _window_stages(inner.take(), outer.take())
                    windows[-1] = {s: windows[-1][s] + stages[s] for s in STAGES}
                else:
                    inner.take(), outer.take()
        if max_frames is None:
            with outer.timed("writer"):
                writer.finish()
            stages = _window_stages(inner.take(), outer.take())
            windows[-1] = {s: windows[-1][s] + stages[s] for s in STAGES}
    counts["loop_s"] = clock() - loop_start  # includes the yardsticks and the timers
    counts["opencv_png_s"] = opencv_png_s
    counts["lidar_snapshot_s"], counts["lidar_write_s"] = lidar_snapshot_s, lidar_write_s
    return windows, jpeg_s, counts


def _opencv_png_seconds(frame) -> float:
    """Seconds to write the frame's depth and instance PNGs with OpenCV (the same uint16 maps the writer gets)."""
    depth16 = cv2.imdecode(np.frombuffer(depth_png(frame.depth_m), np.uint8), cv2.IMREAD_UNCHANGED)
    start = clock()
    for image in (depth16, frame.instance):
        ok, _ = cv2.imencode(".png", image, OPENCV_PNG)
        if not ok:
            raise RuntimeError("PNG encoding failed")
    return clock() - start


def ratios(windows: list[dict], jpeg_s: list[float], warmup: int) -> dict:
    """Median over windows of stage / JPEG, ratio of totals, and median milliseconds per window."""
    w, j = windows[warmup:], np.asarray(jpeg_s[warmup:])
    if not len(w):
        raise SystemExit(f"no frames left after {warmup} warm-up frames; pass more --frames or --seconds")
    table = {}
    groups = {s: (s,) for s in STAGES} | {"sensor": SENSOR_STAGES, "writing": WRITE_STAGES, "total": STAGES}
    for name, parts in groups.items():
        per = np.array([sum(x[p] for p in parts) for x in w])
        table[name] = {
            "median_ratio": float(np.median(per / j)),
            "total_ratio": float(per.sum() / j.sum()),
            "median_ms": float(np.median(per) * 1e3),
        }
    return {"jpeg_median_ms": float(np.median(j) * 1e3), "frames_measured": len(w), "stages": table}


def _timed_run(config: SimConfig, max_frames: int | None) -> tuple[list[dict], list[float], dict]:
    with tempfile.TemporaryDirectory() as tmp:
        return time_scene(config, Path(tmp), max_frames)


def _frame_ms(windows: list[dict], warmup: int) -> float:
    """Mean milliseconds of all stages per camera-frame window."""
    w = windows[warmup:]
    return 1e3 * sum(sum(x.values()) for x in w) / len(w)


def whole_process(config_path: Path, seconds: float, jpeg_s: float) -> dict:
    """`simradar generate` of one scene of `seconds` in a fresh process, less an empty interpreter's start-up, per
    camera frame, over `jpeg_s` (the median JPEG encode of this run); and its imports' and compiled kernels' shares.
    The ratio uses the process's CPU seconds (user + system): on a shared machine its wall time also counts the
    other processes' turns (both are recorded). The process runs twice on an empty camera-constants cache of its
    own (simradar.camera.constants_cache): the first run computes and stores them (`cold_*`, what the first
    process on a machine pays), the second reads them back (the ratio: every later process)."""
    def run(cmd: list[str], env: dict | None = None) -> tuple[float, float]:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)

    startup_wall, startup_cpu = min(run([sys.executable, "-c", "pass"]) for _ in range(3))
    imports = "import simradar.cli, simradar.generate, simradar.camera.render, simradar.radar.model, " \
              "simradar.traffic.simulation, simradar.export.scene_writer"
    imports_cpu = min(run([sys.executable, "-c", imports])[1] for _ in range(2)) - startup_cpu
    # The imports plus the first call of a compiled kernel: numba's start-up and the load of its cached code.
    kernel = imports + "; import numpy as np; from simradar.camera import fast; z = np.zeros((1, 1), np.float32); " \
        "fast.finish_pass(np.zeros((1, 1, 3), np.uint8), z, z.copy(), 1.0, None, 0, 0, 0)"
    kernels_cpu = min(run([sys.executable, "-c", kernel])[1] for _ in range(2)) - startup_cpu - imports_cpu
    config = load_sim_config(config_path, ["scenes=1", f"scene_seconds={seconds}"])
    frames = len(scene_plan(config, 0).camera_timestamps_us)
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, SIMRADAR_CACHE_DIR=str(Path(tmp) / "cache"))
        runs = []
        for name in ("cold", "warm"):
            cmd = [sys.executable, "-m", "simradar.cli", "generate", "--config", str(config_path), "--out",
                   str(Path(tmp) / name), "--scenes", "1", "--seconds", str(seconds), "--no-progress"]
            runs.append(run(cmd, env))
    (cold_wall, cold_cpu), (wall_s, cpu_s) = runs
    per_frame = frames * jpeg_s
    return {"scene_seconds": seconds, "camera_frames": frames, "wall_s": wall_s, "cpu_s": cpu_s,
            "cold_wall_s": cold_wall, "cold_cpu_s": cold_cpu, "startup_wall_s": startup_wall,
            "startup_cpu_s": startup_cpu, "imports_cpu_s": imports_cpu, "kernels_cpu_s": kernels_cpu,
            "ratio": (cpu_s - startup_cpu) / per_frame, "cold_ratio": (cold_cpu - startup_cpu) / per_frame,
            "fixed_ratio": (imports_cpu + kernels_cpu) / per_frame,
            "wall_ratio": (wall_s - startup_wall) / per_frame}


def memory_child(config_path: Path, seconds: float) -> dict:
    """Run `generate()` on one scene of `seconds` into a temp folder; tracemalloc peak and ru_maxrss in MiB."""
    config = load_sim_config(config_path, ["scenes=1", f"scene_seconds={seconds}"])
    tracemalloc.start()
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        generate(config, Path(tmp) / "sim", show_progress=False)
        wall = time.perf_counter() - start
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {
        "seconds": seconds,
        "tracemalloc_peak_mib": peak / 2**20,
        "maxrss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,  # Linux: KiB
        "wall_s": wall,
    }


def memory(config_path: Path, seconds: list[float]) -> list[dict]:
    """`memory_child` in a fresh process per episode length (ru_maxrss is a per-process high-water mark)."""
    out = []
    for s in seconds:
        cmd = [sys.executable, __file__, "--config", str(config_path), "--memory-child", str(s)]
        out.append(json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout))
    return out


def print_table(result: dict) -> None:
    t = result["timing"]
    print(f"camera frames measured: {t['frames_measured']}, JPEG encode median {t['jpeg_median_ms']:.2f} ms "
          f"({result['clock']} time; load average {result['load_average'][0]:.2f}) "
          f"({result['counts']['camera_frames']} frames, {result['counts']['radar_sweeps']} sweeps; stages cover "
          f"{100 * t['share_of_loop_timed']:.1f}% of the loop's time)")
    print(f"{'stage':<16}{'median x JPEG':>14}{'total x JPEG':>14}{'median ms':>11}")
    for name, row in t["stages"].items():
        print(f"{name:<16}{row['median_ratio']:>14.2f}{row['total_ratio']:>14.2f}{row['median_ms']:>11.2f}")
    sensor = t["stages"]["sensor"]["total_ratio"]
    verdict = "met" if result["goal_met"] else "NOT met"
    print(f"sensor work = {sensor:.2f}x JPEG (goal <= {GOAL_SENSOR_RATIO}x): {verdict}")
    png = result["truth_png"]
    print(f"truth PNGs: {png['writer_total_ratio']:.2f}x JPEG; the same maps through OpenCV libpng (level 1, RLE, "
          f"SUB; the previous writer) {png['opencv_total_ratio']:.2f}x")
    for row in result["scenarios"]:
        print(f"scenario {row['config_file']}: {row['total_ratio']:.2f}x JPEG per camera frame (sensor "
              f"{row['sensor_ratio']:.2f}x), {row['frame_ms']:.1f} ms per frame = {row['cost_vs_first']:.2f}x the "
              f"first scenario's {result['frame_ms']:.1f} ms (goal <= {GOAL_URBAN_RATIO}x): "
              f"{'met' if row['cost_vs_first'] <= GOAL_URBAN_RATIO else 'NOT met'}")
    if result["lidar"] is not None:
        lid = result["lidar"]
        print(f"lidar ({lid['sweeps']} sweeps over {lid['camera_frames']} camera frames), x JPEG per camera frame: "
              f"simulate {lid['simulate_ratio']:.2f} + own snapshots {lid['snapshot_ratio']:.2f} + writing "
              f"{lid['write_ratio']:.2f} = {lid['total_ratio']:.2f}x (goal <= {GOAL_LIDAR_RATIO}x): "
              f"{'met' if lid['total_ratio'] <= GOAL_LIDAR_RATIO else 'NOT met'}")
    if result["process"] is not None:
        pr = result["process"]
        print(f"whole `simradar generate` of one {pr['scene_seconds']:g} s scene ({pr['camera_frames']} camera "
              f"frames): {pr['cpu_s']:.2f} CPU s - {pr['startup_cpu_s']:.2f} s interpreter start-up = "
              f"{pr['ratio']:.2f}x JPEG per camera frame (goal <= {GOAL_PROCESS_RATIO}x): "
              f"{'met' if pr['ratio'] <= GOAL_PROCESS_RATIO else 'NOT met'}; of it imports {pr['imports_cpu_s']:.2f} "
              f"s and numba's start-up {pr['kernels_cpu_s']:.2f} s ({pr['fixed_ratio']:.2f}x together); wall "
              f"{pr['wall_s']:.2f} s ({pr['wall_ratio']:.2f}x); the first process on the machine (camera constants "
              f"computed, not read back): {pr['cold_cpu_s']:.2f} CPU s ({pr['cold_ratio']:.2f}x)")
    for m in result["memory"]:
        print(f"episode {m['seconds']:>5.1f} s: tracemalloc peak {m['tracemalloc_peak_mib']:.1f} MiB, "
              f"maxrss {m['maxrss_mib']:.1f} MiB, wall {m['wall_s']:.1f} s")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG, help="sim YAML (default: %(default)s)")
    parser.add_argument("--seconds", type=float, default=10.0, help="scene length of the timing run, s")
    parser.add_argument("--frames", type=int, help="stop the timing run after this many camera frames")
    parser.add_argument("--warmup", type=int, default=3, help="camera frames left out of the statistics")
    parser.add_argument("--memory-seconds", type=float, nargs="*", default=[5.0, 30.0],
                        help="episode lengths of the memory runs, s (none: skip)")
    parser.add_argument("--scenarios", type=Path, nargs="*",
                        default=[URBAN_CONFIG] if URBAN_CONFIG.is_file() else [],
                        help="other sim YAMLs timed the same way (default: configs/sim/urban.yaml where it exists)")
    parser.add_argument("--no-lidar", action="store_true", help="skip the run with the rig's lidar enabled")
    parser.add_argument("--process-seconds", type=float, default=8.0,
                        help="scene length of the whole-process run, s (0: skip)")
    parser.add_argument("--clock", choices=sorted(CLOCKS), default="cpu",
                        help="what the stages and the JPEG yardstick are timed in: process CPU seconds (default) or "
                             "wall seconds")
    parser.add_argument("--out", type=Path, help="also write the result as JSON here")
    parser.add_argument("--memory-child", type=float, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    global clock
    clock = CLOCKS[args.clock]
    if args.memory_child is not None:
        print(json.dumps(memory_child(args.config, args.memory_child)))
        return 0

    config = load_sim_config(args.config, ["scenes=1", f"scene_seconds={args.seconds}"])
    windows, jpeg_s, counts = _timed_run(config, args.frames)
    timing = ratios(windows, jpeg_s, args.warmup)
    timed_s = sum(sum(w.values()) for w in windows) + sum(jpeg_s) + sum(counts["opencv_png_s"])
    timing["share_of_loop_timed"] = timed_s / counts["loop_s"]  # near 1: no stage is missing
    jpeg_total = sum(jpeg_s[args.warmup:])
    truth_png = {
        "writer_total_ratio": timing["stages"]["write_png"]["total_ratio"],
        "opencv_total_ratio": sum(counts.pop("opencv_png_s")[args.warmup:]) / jpeg_total,
    }
    frame_ms = _frame_ms(windows, args.warmup)
    scenarios = []
    for path in args.scenarios:
        other = load_sim_config(path, ["scenes=1", f"scene_seconds={args.seconds}"])
        w, j, _ = _timed_run(other, args.frames)
        table = ratios(w, j, args.warmup)["stages"]
        scenarios.append({"config_file": str(path), "total_ratio": table["total"]["total_ratio"],
                          "sensor_ratio": table["sensor"]["total_ratio"], "frame_ms": _frame_ms(w, args.warmup),
                          "cost_vs_first": _frame_ms(w, args.warmup) / frame_ms})
    lidar = None
    if HAS_LIDAR and not args.no_lidar:
        lidar_config = load_sim_config(args.config, ["scenes=1", f"scene_seconds={args.seconds}",
                                                     "rig.lidar.enabled=true"])
        w, j, c = _timed_run(lidar_config, args.frames)
        jpeg_total_s = sum(j[args.warmup:])
        lidar = {"simulate_ratio": ratios(w, j, args.warmup)["stages"]["lidar"]["total_ratio"],
                 "snapshot_ratio": sum(c["lidar_snapshot_s"][args.warmup:]) / jpeg_total_s,
                 "write_ratio": sum(c["lidar_write_s"][args.warmup:]) / jpeg_total_s,
                 "sweeps": c["lidar_sweeps"], "camera_frames": c["camera_frames"]}
        lidar["total_ratio"] = lidar["simulate_ratio"] + lidar["snapshot_ratio"] + lidar["write_ratio"]
    process = None
    if args.process_seconds > 0:
        process = whole_process(args.config, args.process_seconds, timing["jpeg_median_ms"] / 1e3)
    result = {
        "benchmark": "bench_generate",
        "schema_version": BENCH_SCHEMA_VERSION,
        "package_version": simradar.__version__,
        "seed": config.seed,
        "clock": args.clock,
        "config_file": str(args.config),
        "config": config.model_dump(mode="json"),
        "counts": counts,
        "timing": timing,
        "goal_sensor_ratio": GOAL_SENSOR_RATIO,
        "goal_met": timing["stages"]["sensor"]["total_ratio"] <= GOAL_SENSOR_RATIO,
        "truth_png": truth_png,
        "frame_ms": frame_ms,
        "scenarios": scenarios,
        "lidar": lidar,
        "process": process,
        "load_average": list(os.getloadavg()),  # the machine is shared: ratios are taken within this run
        "memory": memory(args.config, list(args.memory_seconds)),
    }
    print_table(result)
    if args.out:
        args.out.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
