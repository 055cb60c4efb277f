"""Run the pipeline's own steps on every keyframe of a simulated dataroot and line their outputs up with truth.

The pipeline steps called here (never re-implemented) are those `star-vlm bench` calls:
`star_vlm.data.loader.iter_keyframes`, `star_vlm.pipeline.radar_queries` (projection, occlusion filter, radar labels),
`star_vlm.pipeline.anno_queries` (box projection, IoU filter, anno labels) and `star_vlm.pipeline.ego_label`.
Truth comes only from the files under DATAROOT/truth (star_vlm.audit.truth).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from star_vlm.audit.projection_error import TruePixels, true_pixels
from star_vlm.audit.truth import (
    AnnotationMotion, EgoMotion, RadarTruth, anno_radial_velocity_truth_mps, camera_velocity_global_mps,
    radar_truth_path, read_annotation_motion, read_ego_motion, read_radar_truth, truth_root,
)
from star_vlm.config import BenchConfig
from star_vlm.data.loader import SkippedSample, iter_keyframes
from star_vlm.data.records import KeyframeRecord
from star_vlm.data.tables import open_nuscenes
from star_vlm.errors import StarVLMError
from star_vlm.labels import query_points_global_m, radial_velocity_camera_mps
from star_vlm.pipeline import anno_queries, ego_label, radar_queries


@dataclass(frozen=True)
class RadarKeyframe:
    """Projected radar points of one keyframe (all its sweeps), pipeline outputs beside truth, one row per point."""

    uv_px: np.ndarray  # (N, 2) pipeline projection of the pcd point (z = 0), original image pixels
    depth_m: np.ndarray  # (N,) camera-frame depth of that projection
    kept: np.ndarray  # (N,) bool: kept by the pipeline's occlusion filter at the configured N and tau
    label_radial_velocity_mps: np.ndarray  # (N,) pipeline label, radar frame
    label_motion: np.ndarray  # (N,) int8 pipeline motion code (1 moving, 0 static, -1 unknown)
    truth_radial_velocity_mps: np.ndarray  # (N,) relative to the radar
    truth_moving: np.ndarray  # (N,) bool
    truth_visible: np.ndarray  # (N,) bool, in the frame named by the truth's camera_token
    truth_kind: np.ndarray  # (N,) uint8
    truth_refers_to_keyframe: np.ndarray  # (N,) bool: truth camera_token is this keyframe's camera
    pixels: TruePixels  # true pixels of the scatterers, (N,) rows


@dataclass(frozen=True)
class AnnoKeyframe:
    """Boxes of one keyframe that the bench queries and that have a finite devkit box velocity, one row per box."""

    label_radial_velocity_mps: np.ndarray  # (M,) pipeline label (devkit box_velocity, pose-difference camera v)
    label_box_only_mps: np.ndarray  # (M,) same label with the TRUE camera velocity (isolates box_velocity error)
    truth_radial_velocity_mps: np.ndarray  # (M,)
    label_motion: np.ndarray  # (M,) int8
    truth_moving: np.ndarray  # (M,) bool
    box_velocity_error_mps: np.ndarray  # (M,) |devkit box_velocity - truth velocity|, global xy plane


@dataclass(frozen=True)
class AuditData:
    """Everything the audit metrics are computed from."""

    radar: list[RadarKeyframe]  # one per audited keyframe
    anno: list[AnnoKeyframe]  # one per audited keyframe
    ego_label_speed_mps: np.ndarray  # (K,) pipeline ego label per keyframe
    ego_truth_speed_mps: np.ndarray  # (K,) ego_motion.json speed at the keyframe camera
    skipped: list[SkippedSample]  # samples the loader could not use, with the reason
    boxes_without_velocity: int  # devkit box_velocity NaN (a box with no neighbouring annotation)


def _truth_rows(truth: RadarTruth, rows: np.ndarray) -> RadarTruth:
    if len(rows) and rows.max() >= len(truth):
        raise StarVLMError(f"{truth.path}: has {len(truth)} rows, the pcd has row {int(rows.max())}")
    return RadarTruth(truth.path, truth.position_radar_m[rows], truth.radial_velocity_mps[rows],
                      truth.radial_velocity_comp_mps[rows], truth.kind[rows], truth.instance_token[rows],
                      truth.moving[rows], truth.visible[rows], truth.camera_token)


def radar_keyframe(record: KeyframeRecord, cfg: BenchConfig, dataroot: Path,
                   anno_truth: dict[str, AnnotationMotion]) -> RadarKeyframe:
    """Pipeline projection, occlusion filter and labels of one keyframe, beside the truth of the same pcd rows."""
    queries = radar_queries(record, cfg)
    proj, kept, labels = queries.projected, queries.kept, queries.labels
    if not record.sweeps:
        raise StarVLMError(f"sample {record.sample_token}: keyframe has no radar sweep")
    if np.any(np.diff(proj.sweep_index) < 0):
        raise StarVLMError("project_keyframe returned points not grouped by sweep; the audit cannot align truth")
    rows_list, pixels, refers = [], [], []
    for i, sweep in enumerate(record.sweeps):
        sel = proj.sweep_index == i
        truth = read_radar_truth(radar_truth_path(dataroot, cfg.radar.channel, Path(sweep.path).name))
        rows = _truth_rows(truth, proj.pcd_row[sel])
        rows_list.append(rows)
        pixels.append(true_pixels(rows.position_radar_m, rows.instance_token, sweep, record, anno_truth))
        refers.append(np.full(int(sel.sum()), truth.camera_token == record.camera.token))
    return RadarKeyframe(
        uv_px=proj.uv_px, depth_m=proj.depth_m, kept=kept,
        label_radial_velocity_mps=labels.radial_velocity_mps, label_motion=labels.motion,
        truth_radial_velocity_mps=np.concatenate([r.radial_velocity_mps for r in rows_list]),
        truth_moving=np.concatenate([r.moving for r in rows_list]),
        truth_visible=np.concatenate([r.visible for r in rows_list]),
        truth_kind=np.concatenate([r.kind for r in rows_list]),
        truth_refers_to_keyframe=np.concatenate(refers), pixels=TruePixels.concatenate(pixels),
    )


def anno_keyframe(record: KeyframeRecord, cfg: BenchConfig, anno_truth: dict[str, AnnotationMotion],
                  ego: EgoMotion) -> tuple[AnnoKeyframe, int]:
    """STAR-Bench-anno labels of the boxes the bench queries (IoU filter, query in image) against truth.

    Also returns how many of those boxes have no devkit box velocity (NaN: no neighbouring annotation).
    """
    ann = record.annotations
    queries = anno_queries(record, cfg)
    finite = np.isfinite(ann.velocity_global_mps).all(axis=1)
    idx = np.flatnonzero(queries.selected & finite)
    missing = [ann.tokens[i] for i in idx if ann.tokens[i] not in anno_truth]
    if missing:
        raise StarVLMError(f"annotation_motion.json: no record for sample_annotation '{missing[0]}'")
    truth = [anno_truth[ann.tokens[i]] for i in idx]
    truth_v = np.array([t.velocity_global_mps for t in truth]).reshape(-1, 3)
    cam_pos = (record.camera.global_from_ego @ record.camera.ego_from_camera)[:3, 3]
    v_cam_true = camera_velocity_global_mps(record.camera.global_from_ego, record.camera.ego_from_camera, ego)
    query = query_points_global_m(ann.center_global_m[idx], ann.size_wlh_m[idx], cfg.anno.query_height_m)
    box_v = ann.velocity_global_mps[idx]
    return AnnoKeyframe(
        label_radial_velocity_mps=queries.radial_velocity_mps[idx],
        label_box_only_mps=radial_velocity_camera_mps(query, box_v, cam_pos, v_cam_true),
        truth_radial_velocity_mps=anno_radial_velocity_truth_mps(query, truth_v, cam_pos, v_cam_true),
        label_motion=queries.motion[idx],
        truth_moving=np.array([t.moving for t in truth], dtype=bool),
        box_velocity_error_mps=np.linalg.norm(box_v[:, :2] - truth_v[:, :2], axis=1),
    ), int((queries.selected & ~finite).sum())


def collect(dataroot: str | Path, version: str, cfg: BenchConfig) -> AuditData:
    """Every keyframe of DATAROOT/VERSION through the pipeline, with its truth."""
    dataroot = Path(dataroot)
    truth_root(dataroot)
    nusc = open_nuscenes(dataroot, version)
    ego_truth = read_ego_motion(dataroot, version)
    anno_truth = read_annotation_motion(dataroot, version)
    radar, anno, ego_labels, ego_true, skipped = [], [], [], [], []
    boxes_without_velocity = 0
    for item in iter_keyframes(nusc, cfg):
        if isinstance(item, SkippedSample):
            skipped.append(item)
            continue
        if item.camera.token not in ego_truth:
            raise StarVLMError(f"{dataroot / 'truth' / version / 'ego_motion.json'}: no record for camera "
                               f"sample_data '{item.camera.token}'")
        ego = ego_truth[item.camera.token]
        radar.append(radar_keyframe(item, cfg, dataroot, anno_truth))
        anno_rows, no_velocity = anno_keyframe(item, cfg, anno_truth, ego)
        anno.append(anno_rows)
        boxes_without_velocity += no_velocity
        ego_labels.append(ego_label(item))
        ego_true.append(ego.speed_mps)
    if not radar:
        reasons = "; ".join(s.reason for s in skipped[:3])
        raise StarVLMError(f"{dataroot / version}: no keyframe could be audited ({len(skipped)} skipped: {reasons})")
    return AuditData(radar, anno, np.array(ego_labels), np.array(ego_true), skipped, boxes_without_velocity)
