"""Where the true scatterer behind each radar point lands in the camera image, for the projection-error audit.

Three true pixels per point, each through the pipeline's own transforms (`star_vlm.projection`):
  static      truth `position_radar_m` (true z, no noise) at the radar time, static-world chain
              radar -> ego(t_radar) -> global -> ego(t_camera) -> camera (what the devkit chain assumes);
  static_z0   the same point with z = 0 in the radar frame (a 2D radar reports no height);
  moved       the true point carried with its body to the camera time, then into the camera.
The pipeline pixel (pcd x, y, z = 0 with noise) minus these splits the error into measurement noise
(pipeline - static_z0), the missing height (static_z0 - static) and the time offset (static - moved).

Body motion between t_radar and t_camera: the annotated box at the sample (camera keyframe) time gives the centre c,
velocity v and yaw rate w (annotation_motion.json); the body is taken as moving at constant v and w over the
offset dt = t_camera - t_radar (|dt| < one radar period, ~40 ms), so p_cam = c + Rz(w dt)(p_radar - (c - v dt)).
Points of bodies without an annotation in the sample (and static scenery) are not moved.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from star_vlm.audit.truth import AnnotationMotion
from star_vlm.data.records import KeyframeRecord, RadarSweep
from star_vlm.filters.inputs import FilterInputs
from star_vlm.projection import apply_transform, camera_from_sensor, invert_rigid, pinhole

MIN_DEPTH_M = 0.1  # a true pixel needs the point this far in front of the camera


@dataclass(frozen=True)
class TruePixels:
    """(N,) rows aligned with the projected radar points."""

    uv_static_px: np.ndarray  # (N, 2)
    uv_static_z0_px: np.ndarray  # (N, 2)
    uv_moved_px: np.ndarray  # (N, 2)
    in_front: np.ndarray  # (N,) bool: all three true points deeper than MIN_DEPTH_M
    body_moved: np.ndarray  # (N,) bool: the point belongs to an annotated body and was carried with it

    @staticmethod
    def concatenate(parts: list["TruePixels"]) -> "TruePixels":
        return TruePixels(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                            ("uv_static_px", "uv_static_z0_px", "uv_moved_px", "in_front", "body_moved")))


def _project(camera_from_x: np.ndarray, points_m: np.ndarray, intrinsic: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    cam = apply_transform(camera_from_x, points_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        return pinhole(cam, intrinsic), cam[:, 2]


def carry_with_bodies(points_global_m: np.ndarray, centre_global_m: np.ndarray, velocity_global_mps: np.ndarray,
                      yaw_rate_radps: np.ndarray, dt_s: float | np.ndarray) -> np.ndarray:
    """(N, 3) points moved rigidly by dt_s with bodies whose centre is at `centre_global_m` at the END time.

    Rows are per point: centre (N, 3), velocity (N, 3), yaw rate (N,), dt_s one value or (N,); constant v and w.
    """
    angle = yaw_rate_radps * dt_s
    rel = points_global_m - (centre_global_m - velocity_global_mps * np.reshape(dt_s, (-1, 1)))
    c, s = np.cos(angle), np.sin(angle)
    rotated = np.stack([c * rel[:, 0] - s * rel[:, 1], s * rel[:, 0] + c * rel[:, 1], rel[:, 2]], axis=1)
    return centre_global_m + rotated


def true_pixels(position_radar_m: np.ndarray, instance_token: np.ndarray, sweep: RadarSweep, record: KeyframeRecord,
                anno_truth: dict[str, AnnotationMotion]) -> TruePixels:
    """TruePixels of (N, 3) true radar-frame points of `sweep` in `record`'s keyframe camera."""
    camera = record.camera
    cam_from_radar = camera_from_sensor(sweep.ego_from_radar, sweep.global_from_ego, camera)
    cam_from_global = invert_rigid(camera.ego_from_camera) @ invert_rigid(camera.global_from_ego)
    flat = position_radar_m * np.array([1.0, 1.0, 0.0])
    uv_static, z_static = _project(cam_from_radar, position_radar_m, camera.intrinsic)
    uv_z0, z_z0 = _project(cam_from_radar, flat, camera.intrinsic)

    ann = record.annotations
    by_instance = {inst: i for i, (inst, tok) in enumerate(zip(ann.instance_tokens, ann.tokens)) if tok in anno_truth}
    box = np.array([by_instance.get(str(t), -1) if t else -1 for t in instance_token], dtype=np.int64)
    moved = box >= 0
    points_global = apply_transform(sweep.global_from_ego @ sweep.ego_from_radar, position_radar_m)
    if moved.any():
        rows = box[moved]
        motion = [anno_truth[ann.tokens[i]] for i in rows]
        dt_s = 1e-6 * (camera.timestamp_us - sweep.timestamp_us)
        points_global[moved] = carry_with_bodies(
            points_global[moved], ann.center_global_m[rows], np.array([m.velocity_global_mps for m in motion]),
            np.array([m.yaw_rate_radps for m in motion]), dt_s)
    uv_moved, z_moved = _project(cam_from_global, points_global, camera.intrinsic)
    in_front = (z_static > MIN_DEPTH_M) & (z_z0 > MIN_DEPTH_M) & (z_moved > MIN_DEPTH_M)
    return TruePixels(uv_static, uv_z0, uv_moved, in_front, moved)


def true_pixels_batch(inputs: FilterInputs, position_radar_m: np.ndarray, instance_token: np.ndarray,
                      ann_instance_tokens: tuple[str, ...], anno_truth: dict[str, AnnotationMotion],
                      dt_s: np.ndarray) -> TruePixels:
    """`true_pixels` of every projected point of a batch at once.

    position_radar_m (N, 3) and instance_token (N,) are the truth rows of the points of `inputs`;
    ann_instance_tokens (A,) the instance of each annotation row of the batch; dt_s (N,) = t_camera - t_radar of
    each point's sweep and keyframe camera. A point is carried with its body where its instance has an annotation
    in its own keyframe that annotation_motion.json knows.
    """
    batch, n = inputs.batch, len(inputs)
    cam_from_radar = batch.camera_from_radar[inputs.point_sweep]
    intrinsic = batch.intrinsic[inputs.keyframe]

    def project(camera_from_x: np.ndarray, points_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cam = np.einsum("nij,nj->ni", camera_from_x[:, :3, :3], points_m) + camera_from_x[:, :3, 3]
        uvw = np.einsum("nij,nj->ni", intrinsic, cam)
        with np.errstate(divide="ignore", invalid="ignore"):
            return uvw[:, :2] / uvw[:, 2:3], cam[:, 2]

    uv_static, z_static = project(cam_from_radar, position_radar_m)
    uv_z0, z_z0 = project(cam_from_radar, position_radar_m * np.array([1.0, 1.0, 0.0]))
    known = np.array([t in anno_truth for t in batch.ann_tokens], dtype=bool)
    ann_keys = np.char.add(np.char.add(batch.ann_keyframe.astype(str), "|"), np.array(ann_instance_tokens, dtype=str))
    ann_rows = np.flatnonzero(known & (np.array(ann_instance_tokens, dtype=str) != ""))
    order = ann_rows[np.argsort(ann_keys[ann_rows], kind="stable")]
    point_keys = np.char.add(np.char.add(inputs.keyframe.astype(str), "|"), instance_token.astype(str))
    box = np.full(n, -1, dtype=np.int64)
    if len(order):
        sorted_keys = ann_keys[order]
        pos = np.minimum(np.searchsorted(sorted_keys, point_keys), len(order) - 1)
        hit = (instance_token != "") & (sorted_keys[pos] == point_keys)
        box[hit] = order[pos[hit]]
    moved = box >= 0
    g = inputs.global_from_radar
    points_global = np.einsum("nij,nj->ni", g[:, :3, :3], position_radar_m) + g[:, :3, 3]
    if moved.any():
        rows = box[moved]
        motion = [anno_truth[batch.ann_tokens[i]] for i in rows]
        points_global[moved] = carry_with_bodies(
            points_global[moved], batch.ann_center_global_m[rows], np.array([m.velocity_global_mps for m in motion]),
            np.array([m.yaw_rate_radps for m in motion]), dt_s[moved])
    uv_moved, z_moved = project(batch.camera_from_global[inputs.keyframe], points_global)
    in_front = (z_static > MIN_DEPTH_M) & (z_z0 > MIN_DEPTH_M) & (z_moved > MIN_DEPTH_M)
    return TruePixels(uv_static, uv_z0, uv_moved, in_front, moved)

