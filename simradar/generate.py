"""The generation loop: scenes of traffic, sensed at the exact camera and radar timestamps, written as nuScenes.

Per scene: one traffic simulation; the camera (12 Hz) and radar (13 Hz) timestamps are merged and walked in time
order, and each sensor reads the world snapshot at its own timestamp. Random streams per scene and per sensor come
from the run seed through numpy SeedSequence, so a scene can be redone alone and give the same bytes.
"""
from __future__ import annotations

import contextlib
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
from tqdm import tqdm

from simradar.config import SimConfig
from simradar.errors import SimulationInputError
from simradar.export import layout
from simradar.export.dataset import (
    DatasetStateError,
    InstanceRegistry,
    SceneInstances,
    assemble,
    check_resumable,
    manifest,
    read_fragment,
)
from simradar.export.files import remove_temp_files, write_json_atomic
from simradar.export.plan import ScenePlan, plan_scene
from simradar.export.scene_writer import SceneWriter

STREAM_CAMERA, STREAM_RADAR, STREAM_LIDAR = 1, 2, 3  # spawn keys of the sensor streams (traffic: seed + scene)


@dataclass(frozen=True)
class GenerateResult:
    root: Path
    scenes_generated: tuple[int, ...]  # scenes simulated by this call (resume skips finished ones)
    scenes_total: int


def scene_start_us(config: SimConfig, scene_index: int) -> int:
    """Start time of scene `scene_index` in Unix microseconds."""
    period_s = config.scene_seconds + config.export.scene_gap_s
    return int(config.export.start_timestamp_us + round(scene_index * period_s * 1e6))


def stream(config: SimConfig, scene_index: int, sensor: int) -> np.random.Generator:
    """The random stream of one sensor (or the traffic) in one scene."""
    return np.random.default_rng(np.random.SeedSequence(config.seed, spawn_key=(scene_index, sensor)))


def scene_plan(config: SimConfig, scene_index: int) -> ScenePlan:
    """The frame plan of a scene from the sensor rates and phases (raises PlanError if impossible)."""
    from simradar.traffic.timeline import sensor_timestamps_us

    start = scene_start_us(config, scene_index)
    camera, radar = config.rig.camera, config.rig.radar
    camera_us = sensor_timestamps_us(start, config.scene_seconds, camera.rate_hz, camera.phase_s)
    radar_us = sensor_timestamps_us(start, config.scene_seconds, radar.rate_hz, radar.phase_s)
    lidar = config.rig.lidar
    if not lidar.enabled:
        return plan_scene(np.asarray(camera_us), np.asarray(radar_us), config.export)
    from simradar.lidar.beams import crossing_time_before_end_s

    lidar_us = sensor_timestamps_us(start, config.scene_seconds, lidar.rate_hz, lidar.phase_s)
    camera_axis_ego = camera.extrinsic.rotation[:, 2]  # optical axis (camera z) in the ego frame
    lead_us = int(round(crossing_time_before_end_s(lidar, camera_axis_ego) * 1e6))
    return plan_scene(np.asarray(camera_us), np.asarray(radar_us), config.export, np.asarray(lidar_us), lead_us)


def prepare_output(root: Path, resume: bool, overwrite: bool, config: SimConfig) -> None:
    """Check the output folder before anything is written (DatasetStateError on a conflict), then clear it if
    `overwrite` (only a previous simradar dataset is ever deleted)."""
    if resume and overwrite:
        raise DatasetStateError("--resume and --overwrite exclude each other")
    if root.exists() and not root.is_dir():
        raise DatasetStateError(f"{root}: exists and is not a folder")
    occupied = root.is_dir() and any(root.iterdir())
    if not occupied:
        return
    if resume:
        check_resumable(root, config)
    elif overwrite:
        if not (root / layout.manifest_path()).is_file():
            raise DatasetStateError(f"{root}: not a simradar dataset (no {layout.manifest_path()}); not deleting it")
        for child in root.iterdir():
            shutil.rmtree(child) if child.is_dir() else child.unlink()
    else:
        raise DatasetStateError(f"{root}: exists and is not empty; pass --resume or --overwrite")


def scene_traffic(config: SimConfig, scene_index: int):
    """The scene's traffic simulation (its own seed: the same world whoever simulates it, in whatever order)."""
    from simradar.traffic.simulation import TrafficSimulation

    return TrafficSimulation(config.traffic, config.seed, scene_start_us(config, scene_index),
                             scene_index=scene_index, duration_s=config.scene_seconds)


def generate_scene(root: Path, config: SimConfig, scene_index: int, registry: InstanceRegistry | SceneInstances,
                   progress: Callable[[int], None] = lambda n: None, snapshots: Sequence | None = None) -> dict:
    """Simulate and write one scene; returns its fragment (also written under .simradar/).

    `snapshots`: the scene's world at every `scene_plan(...).events()` time, already simulated (a sharded run's
    first pass); None simulates the traffic here."""
    from simradar.camera.render import render_frame
    from simradar.heap import keep_freed_memory
    from simradar.lidar.model import simulate_sweep as simulate_lidar_sweep
    from simradar.radar.model import simulate_sweep

    keep_freed_memory()  # the frame buffers' pages stay mapped from one frame to the next
    plan = scene_plan(config, scene_index)
    world = iter(snapshots) if snapshots is not None else None
    traffic = scene_traffic(config, scene_index) if world is None else None
    writer = SceneWriter(root, config, scene_index, plan, registry)
    camera_rng, radar_rng = stream(config, scene_index, STREAM_CAMERA), stream(config, scene_index, STREAM_RADAR)
    lidar_rng = stream(config, scene_index, STREAM_LIDAR)
    for timestamp_us, sensor, index in plan.events():
        snapshot = traffic.snapshot(timestamp_us) if world is None else next(world)
        if sensor == "camera":
            frame = render_frame(snapshot, config.rig.camera, camera_rng, writer.instance_index(snapshot))
            writer.camera_frame(index, snapshot, frame)
        elif sensor == "radar":
            writer.radar_sweep(index, snapshot, simulate_sweep(snapshot, config.rig.radar, radar_rng))
        else:
            writer.lidar_sweep(index, snapshot, simulate_lidar_sweep(snapshot, config.rig.lidar, lidar_rng))
        progress(1)  # one per event: the bar's total counts camera frames, radar and lidar sweeps
    return writer.finish()


def generate(config: SimConfig, root: Path, resume: bool = False, overwrite: bool = False,
             show_progress: bool = True, workers: int = 1, ray_address: str | None = None) -> GenerateResult:
    """Generate `config.scenes` scenes into `root` (a nuScenes dataroot). See docs/DATA_LAYOUT.md and docs/SCALE.md.

    `workers` > 1 shards the scenes over a local process pool, `ray_address` over a Ray cluster ('auto': the
    running one; a Ray already initialised in this process is used as it is). The bytes written are the same for
    any number of workers and either backend: each scene's world and random streams come from the seed and the
    scene index only, and its instance indices from a registry built in scene order (see `simradar.parallel`)."""
    if workers < 1:
        raise SimulationInputError(f"workers must be >= 1, got {workers}")
    root = Path(root)
    plans = [scene_plan(config, i) for i in range(config.scenes)]  # validates the timeline before any write
    sharded = workers > 1 or ray_address is not None
    with contextlib.ExitStack() as stack:
        if sharded:  # workers started (or the Ray cluster reached) before anything is written
            from simradar.parallel import Backend, generate_sharded

            backend = stack.enter_context(Backend(workers, ray_address))
        prepare_output(root, resume, overwrite, config)
        root.mkdir(parents=True, exist_ok=True)
        remove_temp_files(root)
        write_json_atomic(root / layout.manifest_path(), manifest(config, complete=False))
        fragments = {i: read_fragment(root, i) for i in range(config.scenes)}
        todo = [i for i, fragment in fragments.items() if fragment is None]
        frames = [len(p.camera_timestamps_us) + len(p.radar_timestamps_us) + len(p.lidar_timestamps_us) for p in plans]
        with tqdm(total=sum(frames), unit="frame", disable=not show_progress, dynamic_ncols=True) as bar:
            bar.update(sum(frames[i] for i in fragments if i not in todo))
            if not sharded:
                registry = InstanceRegistry()
                for scene_index in range(config.scenes):
                    if fragments[scene_index] is None:
                        bar.set_description(f"scene {scene_index + 1}/{config.scenes}")
                        fragments[scene_index] = generate_scene(root, config, scene_index, SceneInstances(registry),
                                                                bar.update)
                    else:
                        registry.extend(fragments[scene_index]["instances"])
            else:
                generate_sharded(root, config, fragments, backend, lambda i: bar.update(frames[i]))
                remove_temp_files(root)  # what a worker killed mid-write left (its scene was rerun)
    assemble(root, config, config.scenes)
    return GenerateResult(root, tuple(todo), config.scenes)
