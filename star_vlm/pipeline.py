"""One keyframe through the STAR-Bench steps: projection -> occlusion filters -> labels (no I/O, no images).

`radar_queries` and `anno_queries` return every candidate with its masks, so that the QA writer, the benchmark and
the audits all read the same numbers.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from star_vlm.config import BenchConfig
from star_vlm.data.records import KeyframeRecord
from star_vlm.filters import iou_keep_mask, occlusion_keep_mask
from star_vlm.labels import (
    RadarLabels,
    anno_motion,
    ego_speed_mps,
    query_points_global_m,
    radar_labels,
    radial_velocity_camera_mps,
)
from star_vlm.projection import (
    ProjectedRadar,
    apply_transform,
    box_corners_m,
    camera_from_global,
    in_image,
    pinhole,
    project_boxes,
    project_keyframe,
)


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
    projected = project_keyframe(record, cfg.projection.min_depth_m, cfg.projection.border_px)
    kept = occlusion_keep_mask(projected.uv_px, projected.depth_m, cfg.occlusion.radius_px,
                               cfg.occlusion.depth_margin_m, cfg.occlusion.mode)
    return RadarQueries(projected, kept, radar_labels(projected.points))


def anno_queries(record: KeyframeRecord, cfg: BenchConfig) -> AnnoQueries:
    ann, cam = record.annotations, record.camera
    corners = box_corners_m(ann.center_global_m, ann.size_wlh_m, ann.rotation_global)
    xyxy, valid = project_boxes(corners, cam)
    query = query_points_global_m(ann.center_global_m, ann.size_wlh_m, cfg.anno.query_height_m)
    query_cam = apply_transform(camera_from_global(cam), query)
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = pinhole(query_cam, cam.intrinsic).reshape(-1, 2)
    inside = in_image(uv, query_cam[:, 2], cam.width_px, cam.height_px, cfg.projection.min_depth_m,
                      cfg.projection.border_px)
    cam_position = (cam.global_from_ego @ np.append(cam.ego_from_camera[:3, 3], 1.0))[:3]
    distance = np.linalg.norm(query - cam_position, axis=1)
    iou_kept = np.zeros(len(distance), dtype=bool)
    iou_kept[valid] = iou_keep_mask(xyxy[valid], distance[valid], cfg.anno.iou_threshold)
    return AnnoQueries(
        box_xyxy_px=xyxy, box_valid=valid, iou_kept=iou_kept, query_uv_px=uv, query_in_image=inside,
        distance_m=distance,
        motion=anno_motion(ann.attributes, ann.velocity_global_mps, cfg.anno.moving_speed_threshold_mps),
        radial_velocity_mps=radial_velocity_camera_mps(query, ann.velocity_global_mps, cam_position,
                                                       record.camera_velocity_global_mps),
    )


def ego_label(record: KeyframeRecord) -> float:
    """Ego speed at the keyframe camera time, m/s."""
    return ego_speed_mps(record.ego_velocity_ego_mps)
