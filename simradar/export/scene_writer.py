"""Write one scene as it is generated: camera frames, radar and lidar sweeps and their truth, in time order.

The generation loop hands over each camera frame, radar sweep and lidar sweep at its exact timestamp. A sweep whose `visible`
truth refers to a camera frame that comes later waits for it; a camera frame is kept only while a later sweep still
refers to it, so memory stays flat in the scene length. `finish()` writes the scene's table rows as one atomic
fragment under .simradar/: a scene without a fragment is unfinished and is redone on resume.

With a lidar, annotations are the boxes at the lidar keyframe (the sample timestamp, as nuScenes) and their
visibility comes from the keyframe image, which may be written just before or after that sweep.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from simradar.export import layout
from simradar.export.dataset import InstanceRegistry
from simradar.export.files import encode_jpeg, encode_png, npz_bytes, write_bytes_atomic, write_json_atomic
from simradar.export.pcd import encode_pcd
from simradar.export.pcd_bin import encode_pcd_bin
from simradar.export.plan import ScenePlan
from simradar.export.schema import visibility_token
from simradar.export.tables import SceneTables, log_row, sample_data_token
from simradar.export.truth import annotation_attribute, depth_png, lidar_truth_arrays, radar_truth_arrays
from simradar.export.visibility import box_visible_fractions, radar_points_visible
from simradar.lidar.counts import points_in_boxes
from simradar.world import Boxes, EgoState, WorldSnapshot


@dataclass(frozen=True)
class _HeldCamera:
    ego: EgoState
    vehicles: Boxes
    depth_m: np.ndarray  # (H, W) float32, 0 = no surface


@dataclass(frozen=True)
class _HeldSweep:
    snapshot: WorldSnapshot
    sweep: Any  # simradar.radar RadarSweep
    filename: str


def logfile_name(prefix: str, seed: int, scene_index: int) -> str:
    return f"{prefix}-s{seed}-{scene_index:04d}"


def scene_name(scene_index: int) -> str:
    return f"scene-{scene_index + 1:04d}"


class SceneWriter:
    """Writes the files of scene `scene_index` under `root` following `plan`; `finish()` writes its fragment."""

    def __init__(self, root: Path, config: Any, scene_index: int, plan: ScenePlan, registry: InstanceRegistry):
        self.root, self.config, self.scene_index, self.plan, self.registry = Path(root), config, scene_index, plan, registry
        self.export, self.camera, self.radar = config.export, config.rig.camera, config.rig.radar
        self.lidar = config.rig.lidar
        self.logfile = logfile_name(self.export.log_name_prefix, config.seed, scene_index)
        self.new_ids_start = len(registry.ids)
        log = log_row(config.seed, scene_index, self.logfile, self.export.vehicle_name, self.export.date_captured,
                      self.export.location)
        self.tables = SceneTables(config.seed, scene_index, scene_name(scene_index), self.logfile, log,
                                  plan.sample_timestamps_us, description=f"simradar {self.export.location}")
        self.ego_motion: list[dict] = []
        self.key_boxes: dict[int, list[dict]] = {}  # sample -> annotation candidates (boxes at the sample time)
        self.key_radar_counts: dict[int, dict[str, int]] = {}  # sample -> radar points per instance token
        self.key_visibility: dict[int, dict[str, float]] = {}  # with a lidar: sample -> visible fraction per token
        self.held_cameras: dict[int, _HeldCamera] = {}
        self.held_sweeps: dict[int, _HeldSweep] = {}
        self.last_sweep_of_camera = {int(c): int(r) for r, c in enumerate(plan.radar_camera)}

    # -- sample_data -------------------------------------------------------------------------------------------
    def _sample_data(self, channel: str, index: int, is_key: bool, sample: int, ego: EgoState, fmt: str,
                     width: int, height: int, timestamp_us: int, extension: str | None = None) -> str:
        filename = layout.data_filename(self.logfile, channel, timestamp_us, is_key, extension or fmt)
        token = self.tables.add_sample_data(channel, timestamp_us, filename, fmt, width, height, is_key, sample, ego)
        self.ego_motion.append(
            {
                "sample_data_token": token,
                "timestamp": int(timestamp_us),
                "velocity_ego_mps": ego.velocity_ego_mps.tolist(),
                "speed_mps": ego.speed_mps,
                "yaw_rate_radps": float(ego.yaw_rate_radps),
            }
        )
        return filename

    def instance_index(self, snapshot: WorldSnapshot) -> Mapping[str, int]:
        """Register every box of `snapshot` (vehicles, then scenery) and return the id -> index mapping."""
        for body_id in snapshot.vehicles.ids + snapshot.scenery.ids:
            self.registry.index_of(body_id)
        return self.registry.mapping

    def instance_indices(self, ids: tuple[str, ...]) -> np.ndarray:
        """1-based uint16 instance-map indices of body ids (registering new ones)."""
        return np.array([self.registry.index_of(b) for b in ids], dtype=np.uint16)

    # -- camera ------------------------------------------------------------------------------------------------
    def camera_frame(self, index: int, snapshot: WorldSnapshot, frame: Any) -> None:
        """Write camera frame `index` (jpg, depth and instance truth) and its rows; release waiting sweeps."""
        plan, cam = self.plan, self.camera
        ts = int(plan.camera_timestamps_us[index])
        is_key = bool(plan.camera_is_key[index])
        filename = self._sample_data(cam.channel, index, is_key, int(plan.camera_sample[index]), snapshot.ego, "jpg",
                                     cam.width_px, cam.height_px, ts)
        write_bytes_atomic(self.root / filename, encode_jpeg(frame.rgb, self.export.jpeg_quality))
        write_bytes_atomic(self.root / layout.depth_truth_path(cam.channel, filename), depth_png(frame.depth_m))
        write_bytes_atomic(self.root / layout.instance_truth_path(cam.channel, filename), encode_png(frame.instance))
        if is_key and self.lidar.enabled:
            vehicles = snapshot.vehicles
            fractions = box_visible_fractions(vehicles, self.instance_indices(vehicles.ids), frame.instance,
                                              snapshot.ego, cam)
            self.key_visibility[int(plan.camera_sample[index])] = dict(zip(vehicles.ids, fractions.tolist()))
        elif is_key:
            self._keyframe_boxes(int(plan.camera_sample[index]), snapshot, frame.instance)
        if index in self.last_sweep_of_camera:
            self.held_cameras[index] = _HeldCamera(snapshot.ego, snapshot.vehicles, frame.depth_m)
        for r in sorted(r for r in self.held_sweeps if int(plan.radar_camera[r]) == index):
            self._write_sweep(r, self.held_sweeps.pop(r))

    def _annotated_vehicles(self, snapshot: WorldSnapshot) -> Boxes:
        vehicles = snapshot.vehicles
        offset = vehicles.center_global_m[:, :2] - np.asarray(snapshot.ego.position_global_m, float)[:2]
        return vehicles.take(np.hypot(offset[:, 0], offset[:, 1]) <= self.export.annotation_range_m)

    def _keyframe_boxes(self, sample: int, snapshot: WorldSnapshot, instance_map: np.ndarray | None,
                        lidar_counts: np.ndarray | None = None) -> None:
        """Annotation candidates of `sample` from the boxes of `snapshot`; their visibility from `instance_map`,
        or (None, with a lidar) later from the keyframe image's fractions."""
        vehicles = self._annotated_vehicles(snapshot)
        fractions = None if instance_map is None else box_visible_fractions(
            vehicles, self.instance_indices(vehicles.ids), instance_map, snapshot.ego, self.camera)
        candidates = []
        for i, token in enumerate(vehicles.ids):
            speed = float(np.linalg.norm(vehicles.velocity_global_mps[i]))
            candidates.append(
                {
                    "instance_token": token,
                    "category": vehicles.category[i],
                    "center": vehicles.center_global_m[i],
                    "size": vehicles.size_wlh_m[i],
                    "yaw": float(vehicles.yaw_global_rad[i]),
                    "attribute": annotation_attribute(speed, token in snapshot.parked_ids,
                                                      self.export.moving_speed_threshold_mps),
                    "visibility": None if fractions is None else visibility_token(float(fractions[i])),
                    "num_lidar_pts": 0 if lidar_counts is None else int(lidar_counts[i]),
                    "velocity": vehicles.velocity_global_mps[i],
                    "yaw_rate": float(vehicles.yaw_rate_radps[i]),
                    "moving": speed > self.export.moving_speed_threshold_mps,
                }
            )
        self.key_boxes[sample] = candidates

    # -- radar -------------------------------------------------------------------------------------------------
    def radar_sweep(self, index: int, snapshot: WorldSnapshot, sweep: Any) -> None:
        """Write radar sweep `index` (pcd) now; its truth now or once its camera frame has been written."""
        plan, radar = self.plan, self.radar
        ts = int(plan.radar_timestamps_us[index])
        is_key = bool(plan.radar_is_key[index])
        filename = self._sample_data(radar.channel, index, is_key, int(plan.radar_sample[index]), snapshot.ego, "pcd",
                                     0, 0, ts)
        write_bytes_atomic(self.root / filename, encode_pcd(sweep.fields))
        if is_key:
            tokens, counts = np.unique(np.asarray(sweep.instance_token, dtype=str), return_counts=True)
            self.key_radar_counts[int(plan.radar_sample[index])] = {
                str(t): int(c) for t, c in zip(tokens, counts) if t
            }
        held = _HeldSweep(snapshot, sweep, filename)
        if int(plan.radar_camera[index]) in self.held_cameras:
            self._write_sweep(index, held)
        else:
            self.held_sweeps[index] = held

    def _write_sweep(self, index: int, held: _HeldSweep) -> None:
        camera_index = int(self.plan.radar_camera[index])
        cam = self.held_cameras[camera_index]
        sweep, snapshot = held.sweep, held.snapshot
        visible = radar_points_visible(
            sweep.position_radar_m, sweep.kind, np.asarray(sweep.body_id, dtype=str), snapshot.ego, snapshot.vehicles,
            cam.ego, cam.vehicles, self.radar, self.camera, cam.depth_m, self.export.visibility_tolerance_m,
            self.export.visibility_tolerance_rel,
        )
        camera_token = sample_data_token(self.config.seed, self.scene_index, self.camera.channel,
                                         int(self.plan.camera_timestamps_us[camera_index]))
        arrays = radar_truth_arrays(sweep, visible, camera_token)
        write_bytes_atomic(self.root / layout.radar_truth_path(self.radar.channel, held.filename), npz_bytes(arrays))
        if self.last_sweep_of_camera[camera_index] == index:
            del self.held_cameras[camera_index]

    # -- lidar -------------------------------------------------------------------------------------------------
    def lidar_sweep(self, index: int, snapshot: WorldSnapshot, sweep: Any) -> None:
        """Write lidar sweep `index` (.pcd.bin and truth); at a keyframe, the annotation boxes with num_lidar_pts."""
        plan, lidar = self.plan, self.lidar
        ts = int(plan.lidar_timestamps_us[index])
        is_key = bool(plan.lidar_is_key[index])
        filename = self._sample_data(lidar.channel, index, is_key, int(plan.lidar_sample[index]), snapshot.ego, "pcd",
                                     0, 0, ts, extension="pcd.bin")
        write_bytes_atomic(self.root / filename, encode_pcd_bin(sweep.points))
        hit = np.flatnonzero(np.bincount(sweep.body[sweep.body >= 0], minlength=len(sweep.body_ids)))  # sorted ids
        lut = np.zeros(len(sweep.body_ids) + 1, dtype=np.uint16)  # body index (-1 last) -> 1-based row of ids
        lut[hit] = np.arange(1, len(hit) + 1)
        arrays = lidar_truth_arrays(sweep, lut[sweep.body], np.array([sweep.body_ids[i] for i in hit], dtype=str))
        write_bytes_atomic(self.root / layout.lidar_truth_path(lidar.channel, filename), npz_bytes(arrays))
        if is_key:
            points_global = snapshot.ego.pose.compose(lidar.extrinsic).apply(sweep.points[:, :3].astype(float))
            counts = points_in_boxes(points_global, self._annotated_vehicles(snapshot))
            self._keyframe_boxes(int(plan.lidar_sample[index]), snapshot, None, counts)

    # -- end of scene ------------------------------------------------------------------------------------------
    def finish(self) -> dict:
        """Add the annotations, write the scene's fragment atomically and return it."""
        if self.held_sweeps:
            raise RuntimeError(f"scene {self.scene_index}: sweeps {sorted(self.held_sweeps)} never got their camera")
        annotation_motion = []
        for sample in sorted(self.key_boxes):
            counts = self.key_radar_counts.get(sample, {})
            for box in self.key_boxes[sample]:
                visibility = box["visibility"] or visibility_token(
                    self.key_visibility[sample].get(box["instance_token"], 0.0))
                token = self.tables.add_annotation(
                    sample, box["instance_token"], box["category"], box["center"], box["size"], box["yaw"],
                    box["attribute"], visibility, counts.get(box["instance_token"], 0), box["num_lidar_pts"],
                )
                annotation_motion.append(
                    {
                        "sample_annotation_token": token,
                        "velocity_global_mps": np.asarray(box["velocity"], float).tolist(),
                        "yaw_rate_radps": box["yaw_rate"],
                        "moving": bool(box["moving"]),
                    }
                )
        fragment = {
            "scene_index": self.scene_index,
            "tables": self.tables.rows(),
            "instances": self.registry.ids[self.new_ids_start:],
            "ego_motion": sorted(self.ego_motion, key=lambda r: (r["timestamp"], r["sample_data_token"])),
            "annotation_motion": annotation_motion,
        }
        write_json_atomic(self.root / layout.fragment_path(self.scene_index), fragment)
        return fragment
