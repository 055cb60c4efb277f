"""The generation loop: scenes of traffic, sensed at the exact camera and radar timestamps, written as nuScenes.

Per scene: one traffic simulation; the camera (12 Hz) and radar (13 Hz) timestamps are merged and walked in time
order, and each sensor reads the world snapshot at its own timestamp. Random streams per scene and per sensor come
from the run seed through numpy SeedSequence, so a scene can be redone alone and give the same bytes.
"""
from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
from tqdm import tqdm

from simradar.config import SimConfig
from simradar.export import layout
from simradar.export.dataset import (
    DatasetStateError,
    InstanceRegistry,
    assemble,
    check_resumable,
    manifest,
    read_fragment,
)
from simradar.export.files import remove_temp_files, write_json_atomic
from simradar.export.plan import ScenePlan, plan_scene
from simradar.export.scene_writer import SceneWriter

STREAM_CAMERA, STREAM_RADAR = 1, 2  # spawn keys of the sensor streams (traffic seeds itself from seed + scene)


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
    return plan_scene(np.asarray(camera_us), np.asarray(radar_us), config.export)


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


def generate_scene(root: Path, config: SimConfig, scene_index: int, registry: InstanceRegistry,
                   progress: Callable[[int], None] = lambda n: None) -> dict:
    """Simulate and write one scene; returns its fragment (also written under .simradar/)."""
    from simradar.camera.render import render_frame
    from simradar.radar.model import simulate_sweep
    from simradar.traffic.simulation import TrafficSimulation

    plan = scene_plan(config, scene_index)
    traffic = TrafficSimulation(config.traffic, config.seed, scene_start_us(config, scene_index),
                                scene_index=scene_index, duration_s=config.scene_seconds)
    writer = SceneWriter(root, config, scene_index, plan, registry)
    camera_rng, radar_rng = stream(config, scene_index, STREAM_CAMERA), stream(config, scene_index, STREAM_RADAR)
    for timestamp_us, sensor, index in plan.events():
        snapshot = traffic.snapshot(timestamp_us)
        if sensor == "camera":
            frame = render_frame(snapshot, config.rig.camera, camera_rng, writer.instance_index(snapshot))
            writer.camera_frame(index, snapshot, frame)
        else:
            writer.radar_sweep(index, snapshot, simulate_sweep(snapshot, config.rig.radar, radar_rng))
        progress(1)
    return writer.finish()


def generate(config: SimConfig, root: Path, resume: bool = False, overwrite: bool = False,
             show_progress: bool = True) -> GenerateResult:
    """Generate `config.scenes` scenes into `root` (a nuScenes dataroot). See docs/DATA_LAYOUT.md."""
    root = Path(root)
    plans = [scene_plan(config, i) for i in range(config.scenes)]  # validates the timeline before any write
    prepare_output(root, resume, overwrite, config)
    root.mkdir(parents=True, exist_ok=True)
    remove_temp_files(root)
    write_json_atomic(root / layout.manifest_path(), manifest(config, complete=False))
    registry = InstanceRegistry()
    done: list[int] = []
    total = sum(len(p.camera_timestamps_us) + len(p.radar_timestamps_us) for p in plans)
    with tqdm(total=total, unit="frame", disable=not show_progress, dynamic_ncols=True) as bar:
        for scene_index, plan in enumerate(plans):
            bar.set_description(f"scene {scene_index + 1}/{config.scenes}")
            fragment = read_fragment(root, scene_index)
            if fragment is None:
                fragment = generate_scene(root, config, scene_index, registry, bar.update)
                done.append(scene_index)
            else:
                registry.extend(fragment["instances"])
                bar.update(len(plan.camera_timestamps_us) + len(plan.radar_timestamps_us))
    assemble(root, config, config.scenes)
    return GenerateResult(root, tuple(done), config.scenes)
