"""Keyframes through the STAR-Bench steps: projection -> occlusion filters -> labels (no I/O, no images).

One path: `radar_queries_batch`, `anno_queries_batch` and `ego_labels_batch` compute every candidate of a whole
`KeyframeBatch` with its masks in one pass; `.keyframe_queries(b)` gives keyframe b's `RadarQueries` /
`AnnoQueries`. `radar_queries` / `anno_queries` / `ego_label` are the batch of one record (tests, stress).
`star_vlm.pipeline_run.run_pipeline` runs these over a dataroot for the bench, the audits and the main job.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from star_vlm.config import BenchConfig
from star_vlm.data.batch import KeyframeBatch, batch_from_records
from star_vlm.data.records import KeyframeRecord
from star_vlm.data.lidar import LidarSource
from star_vlm.filters import FilterInputs, apply_filter, iou_keep_mask_batch
from star_vlm.labels import (
    RadarLabels,
    anno_motion_from_codes,
    ego_speed_mps,
    query_points_global_m,
    radar_labels,
    radial_velocity_camera_mps,
)
from star_vlm.projection import ProjectedRadar, project_boxes_indexed, project_indexed


@dataclass(frozen=True)
class RadarQueries:
    """Projected radar points of a keyframe, the occlusion filter's verdict and the labels of every point."""

    projected: ProjectedRadar
    kept: np.ndarray  # (N,) bool: survives the occlusion filter
    labels: RadarLabels


@dataclass(frozen=True)
class AnnoQueries:
    """Boxes of a keyframe: 2D boxes, IoU verdict, the query point and its labels (one row per annotation)."""

    box_xyxy_px: np.ndarray  # (M, 4) original pixels
    box_valid: np.ndarray  # (M,) some corner in front of the camera and a non-empty box in the image
    iou_kept: np.ndarray  # (M,) bool: valid and not hidden behind a nearer kept box (IoU filter)
    query_uv_px: np.ndarray  # (M, 2) query point (box centre at query height) in original pixels
    query_in_image: np.ndarray  # (M,) bool: depth > min depth and inside the image
    distance_m: np.ndarray  # (M,) camera origin -> query point
    motion: np.ndarray  # (M,) int8
    radial_velocity_mps: np.ndarray  # (M,) relative to the camera; NaN where the box velocity is unknown

    @property
    def selected(self) -> np.ndarray:
        """(M,) bool: the boxes that become queries."""
        return self.iou_kept & self.query_in_image


def radar_queries(record: KeyframeRecord, cfg: BenchConfig) -> RadarQueries:
    """`radar_queries_batch` of the batch of one keyframe record."""
    return radar_queries_batch(batch_from_records([record]), cfg).keyframe_queries(0)


def anno_queries(record: KeyframeRecord, cfg: BenchConfig) -> AnnoQueries:
    """`anno_queries_batch` of the batch of one keyframe record."""
    return anno_queries_batch(batch_from_records([record]), cfg).keyframe_queries(0)


def ego_label(record: KeyframeRecord) -> float:
    """Ego speed at the keyframe camera time, m/s (NaN where the sample has no ego poses to difference)."""
    return float(ego_speed_mps(record.ego_velocity_ego_mps))


def _bounds(owner: np.ndarray, count: int) -> np.ndarray:
    """(count + 1,) row offsets of each owner in a non-decreasing owner column."""
    return np.searchsorted(owner, np.arange(count + 1))


@dataclass(frozen=True)
class RadarQueriesBatch:
    """`RadarQueries` of every keyframe of a batch, concatenated by keyframe, then by sweep."""

    keyframe: np.ndarray  # (N,) int64 owner keyframe
    projected: ProjectedRadar  # sweep_index: index among the keyframe's own sweeps
    kept: np.ndarray  # (N,) bool
    labels: RadarLabels
    offsets: np.ndarray  # (B + 1,) rows of keyframe b: offsets[b]:offsets[b + 1]

    def keyframe_queries(self, b: int) -> RadarQueries:
        s = slice(self.offsets[b], self.offsets[b + 1])
        p, lab = self.projected, self.labels
        return RadarQueries(ProjectedRadar(p.uv_px[s], p.depth_m[s], p.points[s], p.pcd_row[s], p.sweep_index[s]),
                            self.kept[s], RadarLabels(lab.radial_velocity_mps[s], lab.motion[s], lab.distance_m[s]))


def radar_queries_batch(batch: KeyframeBatch, cfg: BenchConfig,
                        lidar: LidarSource | None = None) -> RadarQueriesBatch:
    """`radar_queries` of every keyframe: one (compiled) projection, one k-d tree, one label pass."""
    kf = batch.sweep_keyframe[batch.point_sweep]
    uv, depth, inside = project_indexed(batch.points[:, :3], batch.camera_from_radar, batch.point_sweep,
                                        batch.intrinsic, batch.image_size_px, kf, cfg.projection.min_depth_m,
                                        cfg.projection.border_px)
    kf = kf[inside]
    projected = ProjectedRadar(uv[inside], depth[inside], batch.points[inside], batch.pcd_row[inside],
                               batch.sweep_index[batch.point_sweep[inside]])
    kept = apply_filter(cfg.filter, FilterInputs(batch, projected.uv_px, projected.depth_m, kf, projected.points,
                                                 batch.point_sweep[inside], lidar))  # lidar: for the lidar filters
    return RadarQueriesBatch(kf, projected, kept, radar_labels(projected.points), _bounds(kf, len(batch)))


@dataclass(frozen=True)
class AnnoQueriesBatch:
    """`AnnoQueries` of every keyframe of a batch, one row per annotation, concatenated by keyframe."""

    keyframe: np.ndarray  # (A,) int64 owner keyframe
    queries: AnnoQueries  # all rows
    offsets: np.ndarray  # (B + 1,)

    def keyframe_queries(self, b: int) -> AnnoQueries:
        s = slice(self.offsets[b], self.offsets[b + 1])
        q = self.queries
        return AnnoQueries(q.box_xyxy_px[s], q.box_valid[s], q.iou_kept[s], q.query_uv_px[s], q.query_in_image[s],
                           q.distance_m[s], q.motion[s], q.radial_velocity_mps[s])


def anno_queries_batch(batch: KeyframeBatch, cfg: BenchConfig) -> AnnoQueriesBatch:
    """`anno_queries` of every keyframe in one pass (boxes, IoU filter, query points, labels); the box and query
    projections compiled, each row reading its keyframe's camera (projection.py has their numpy reference)."""
    kf = batch.ann_keyframe
    xyxy, valid = project_boxes_indexed(batch.ann_center_global_m, batch.ann_size_wlh_m, batch.ann_rotation_global,
                                        kf, batch.camera_from_global, batch.intrinsic, batch.image_size_px)
    query = query_points_global_m(batch.ann_center_global_m, batch.ann_size_wlh_m, cfg.anno.query_height_m)
    uv, _, inside = project_indexed(query, batch.camera_from_global, kf, batch.intrinsic, batch.image_size_px, kf,
                                    cfg.projection.min_depth_m, cfg.projection.border_px)
    cam_position = batch.camera_position_global_m[kf]
    distance = np.linalg.norm(query - cam_position, axis=1)
    iou_kept = np.zeros(len(distance), dtype=bool)
    iou_kept[valid] = iou_keep_mask_batch(xyxy[valid], distance[valid], kf[valid], cfg.anno.iou_threshold)
    queries = AnnoQueries(
        box_xyxy_px=xyxy, box_valid=valid, iou_kept=iou_kept, query_uv_px=uv, query_in_image=inside,
        distance_m=distance,
        motion=anno_motion_from_codes(batch.ann_attribute_motion, batch.ann_velocity_global_mps,
                                      cfg.anno.moving_speed_threshold_mps),
        radial_velocity_mps=radial_velocity_camera_mps(query, batch.ann_velocity_global_mps, cam_position,
                                                       batch.camera_velocity_global_mps[kf]),
    )
    return AnnoQueriesBatch(kf, queries, _bounds(kf, len(batch)))


def ego_labels_batch(batch: KeyframeBatch) -> np.ndarray:
    """(B,) ego speed at each keyframe camera time, m/s (`ego_label` per keyframe)."""
    return np.linalg.norm(batch.ego_velocity_ego_mps, axis=1)
