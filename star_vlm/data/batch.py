"""Many keyframes as one set of stacked arrays: the input of the batched pipeline (`star_vlm.pipeline.*_batch`).

B keyframes, S radar sweeps, P radar points, A annotations; ragged parts carry the index of their owner
(`sweep_keyframe`, `point_sweep`, `ann_keyframe`), sorted by it, so that one projection, one k-d tree and one
label pass serve the whole batch. `batch_from_records` builds it from `KeyframeRecord`s (the reference path);
`star_vlm.data.batch_loader.load_batch` builds the same arrays straight from the tables. `CameraColumns`: the
keyframes' camera frames as columns (the metadata beside a batch).
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
from nuscenes.nuscenes import NuScenes

from star_vlm.data.records import CameraFrame, KeyframeRecord
from star_vlm.data.tables import token_records, transform_matrices
from star_vlm.labels import attribute_motion
from star_vlm.projection import camera_from_global, camera_from_sensor


@dataclass(frozen=True)
class KeyframeBatch:
    """B keyframes: cameras (B, ...), radar sweeps (S, ...), radar points (P, ...), annotations (A, ...)."""

    sample_tokens: tuple[str, ...]  # (B,)
    camera_tokens: tuple[str, ...]  # (B,) keyframe camera sample_data
    intrinsic: np.ndarray  # (B, 3, 3) pixels
    image_size_px: np.ndarray  # (B, 2) width, height
    camera_from_global: np.ndarray  # (B, 4, 4) global -> camera frame at the camera time
    camera_position_global_m: np.ndarray  # (B, 3) camera origin at the camera time
    camera_velocity_global_mps: np.ndarray  # (B, 3)
    ego_velocity_ego_mps: np.ndarray  # (B, 3) ego-frame origin velocity at the camera time, ego frame; NaN: unknown
    ego_velocity_source: tuple[str, ...]  # (B,) "poses" | "can_bus"
    sweep_tokens: tuple[str, ...]  # (S,) radar sample_data
    sweep_keyframe: np.ndarray  # (S,) int64 owner keyframe, non-decreasing
    sweep_index: np.ndarray  # (S,) int64 index among its keyframe's sweeps (0 = keyframe sweep)
    camera_from_radar: np.ndarray  # (S, 4, 4) radar frame at the sweep time -> camera frame at the camera time
    points: np.ndarray  # (P, 18) radar-frame pcd rows (RADAR_COLUMNS), after the radar filter
    pcd_row: np.ndarray  # (P,) int64 row in the sweep's pcd
    point_sweep: np.ndarray  # (P,) int64 owner sweep, non-decreasing
    ann_tokens: tuple[str, ...]  # (A,) sample_annotation, sorted by token within a keyframe
    ann_keyframe: np.ndarray  # (A,) int64 owner keyframe, non-decreasing
    ann_center_global_m: np.ndarray  # (A, 3)
    ann_size_wlh_m: np.ndarray  # (A, 3)
    ann_rotation_global: np.ndarray  # (A, 3, 3) box -> global
    ann_velocity_global_mps: np.ndarray  # (A, 3) devkit box_velocity; NaN where unknown
    ann_attribute_motion: np.ndarray  # (A,) int8 labels.attribute_motion

    def __len__(self) -> int:
        return len(self.sample_tokens)


def batch_from_records(records: list[KeyframeRecord]) -> KeyframeBatch:
    """The KeyframeBatch of already loaded records (same transforms as the per-keyframe pipeline)."""
    sweeps = [(b, i, sw) for b, rec in enumerate(records) for i, sw in enumerate(rec.sweeps)]
    cams = [rec.camera for rec in records]
    ann = [rec.annotations for rec in records]
    return KeyframeBatch(
        sample_tokens=tuple(rec.sample_token for rec in records),
        camera_tokens=tuple(c.token for c in cams),
        intrinsic=np.array([c.intrinsic for c in cams], dtype=float).reshape(-1, 3, 3),
        image_size_px=np.array([(c.width_px, c.height_px) for c in cams], dtype=float).reshape(-1, 2),
        camera_from_global=np.array([camera_from_global(c) for c in cams]).reshape(-1, 4, 4),
        camera_position_global_m=np.array([(c.global_from_ego @ np.append(c.ego_from_camera[:3, 3], 1.0))[:3]
                                           for c in cams]).reshape(-1, 3),
        camera_velocity_global_mps=np.array([r.camera_velocity_global_mps for r in records]).reshape(-1, 3),
        ego_velocity_ego_mps=np.array([r.ego_velocity_ego_mps for r in records]).reshape(-1, 3),
        ego_velocity_source=tuple(r.ego_velocity_source for r in records),
        sweep_tokens=tuple(sw.token for _, _, sw in sweeps),
        sweep_keyframe=np.array([b for b, _, _ in sweeps], dtype=np.int64),
        sweep_index=np.array([i for _, i, _ in sweeps], dtype=np.int64),
        camera_from_radar=np.array([camera_from_sensor(sw.ego_from_radar, sw.global_from_ego, records[b].camera)
                                    for b, _, sw in sweeps]).reshape(-1, 4, 4),
        points=np.concatenate([sw.points for _, _, sw in sweeps] + [np.zeros((0, 18))]),
        pcd_row=np.concatenate([sw.pcd_row for _, _, sw in sweeps] + [np.zeros(0, np.int64)]).astype(np.int64),
        point_sweep=np.repeat(np.arange(len(sweeps)), [len(sw.points) for _, _, sw in sweeps]).astype(np.int64),
        ann_tokens=tuple(t for a in ann for t in a.tokens),
        ann_keyframe=np.repeat(np.arange(len(ann)), [len(a.tokens) for a in ann]).astype(np.int64),
        ann_center_global_m=np.concatenate([a.center_global_m for a in ann] + [np.zeros((0, 3))]),
        ann_size_wlh_m=np.concatenate([a.size_wlh_m for a in ann] + [np.zeros((0, 3))]),
        ann_rotation_global=np.concatenate([a.rotation_global for a in ann] + [np.zeros((0, 3, 3))]),
        ann_velocity_global_mps=np.concatenate([a.velocity_global_mps for a in ann] + [np.zeros((0, 3))]),
        ann_attribute_motion=attribute_motion(tuple(x for a in ann for x in a.attributes)),
    )


@dataclass(frozen=True)
class CameraColumns:
    """Camera sample_data as columns: `loader.camera_frame` of each of F frames the batch loader has already
    checked (files, sizes, intrinsics), poses and calibrations converted in one vectorised pass. `of` reads them
    from the tables (the reference loader's keyframes); `batch_loader.load_batch` builds the same columns from its
    walk (`Walked.cameras`)."""

    tokens: tuple[str, ...]  # (F,)
    paths: tuple[str, ...]  # (F,) absolute jpg paths
    timestamp_us: np.ndarray  # (F,) int64
    size_px: np.ndarray  # (F, 2) int64 width, height
    intrinsic: np.ndarray  # (F, 3, 3) pixels
    ego_from_camera: np.ndarray  # (F, 4, 4)
    global_from_ego: np.ndarray  # (F, 4, 4)

    @staticmethod
    def of(nusc: NuScenes, tokens: list[str]) -> "CameraColumns":
        sd_of = token_records(nusc, "sample_data")
        sds = list(map(sd_of.__getitem__, tokens))
        pose_of, calib_of = token_records(nusc, "ego_pose"), token_records(nusc, "calibrated_sensor")
        poses = [pose_of[sd["ego_pose_token"]] for sd in sds]
        calibs = [calib_of[sd["calibrated_sensor_token"]] for sd in sds]
        prefix = os.path.join(nusc.dataroot, "")  # prefix + a (relative) table file name = os.path.join(root, name)
        return CameraColumns(
            tuple(tokens), tuple(prefix + sd["filename"] for sd in sds),
            np.array([sd["timestamp"] for sd in sds], dtype=np.int64).reshape(-1),
            np.array([(sd["width"], sd["height"]) for sd in sds], dtype=np.int64).reshape(-1, 2),
            np.array([c["camera_intrinsic"] for c in calibs], dtype=float).reshape(-1, 3, 3),
            transform_matrices(np.array([c["translation"] for c in calibs], dtype=float).reshape(-1, 3),
                               np.array([c["rotation"] for c in calibs], dtype=float).reshape(-1, 4)),
            transform_matrices(np.array([p["translation"] for p in poses], dtype=float).reshape(-1, 3),
                               np.array([p["rotation"] for p in poses], dtype=float).reshape(-1, 4)))

    def frame(self, f: int) -> CameraFrame:
        return CameraFrame(self.tokens[f], self.paths[f], int(self.timestamp_us[f]), int(self.size_px[f, 0]),
                           int(self.size_px[f, 1]), self.intrinsic[f], self.ego_from_camera[f], self.global_from_ego[f])
