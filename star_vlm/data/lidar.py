"""LIDAR_TOP sweeps of a `KeyframeBatch`'s samples, read through the devkit tables and projected into each keyframe
camera (the input of the lidar-based radar filters, `star_vlm.filters`).

A sweep is a nuScenes `.pcd.bin`: float32 rows x, y, z, intensity, ring in the lidar frame at the sweep time. The
keyframe sweep is the sample's own LIDAR_TOP record; `sweeps - 1` earlier ones follow its `prev` links (fewer at a
scene start). Each sweep goes lidar -> ego(t_sweep) -> global -> keyframe camera (the keyframe camera's own pose, one
composed transform), so static points land where the camera sees them. With `move_with_boxes`, points inside an annotated box (the box
taken back to the sweep time along its devkit velocity) are carried with that velocity to the camera time
(translation only), as accumulating methods such as RC-PDA do. Per keyframe only the table walk is Python; every
sweep is memory-mapped (`read_lidar_bin`), culled to the rows that four plane tests may keep in one compiled pass
(`_near_view`: the camera sees about 1/8 of a 360-degree sweep, and not its lowest rings), and those rows go through
one vectorised transform, to the same bits as in the whole sweep.
"""
from __future__ import annotations

import itertools
import mmap
import os
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
from nuscenes.nuscenes import NuScenes
from scipy.spatial import cKDTree

from star_vlm.data.batch import KeyframeBatch
from star_vlm.data.radar_history import RadarHistory, earlier_sweeps
from star_vlm.data.tables import get_record, transform_matrices
from star_vlm.errors import StarVLMError

LIDAR_CHANNEL = "LIDAR_TOP"
LIDAR_COLUMNS = ("x", "y", "z", "intensity", "ring")
MIN_DEPTH_M = 1.0  # in front of the camera by more than this, as the radar projection
BOX_MARGIN_M = 0.2  # a lidar point this close outside a box still moves with it
CARRY_REACH_M = 8.0  # points this far outside the camera's view frustum may still be carried into it
CULL_SLACK_M = 0.05  # margin of the sweep's pre-cull over the exact view test (float32 rounding: ~1e-5 m at 100 m)


@dataclass(frozen=True)
class LidarBatch:
    """Projected lidar points of every keyframe of a batch, sorted by keyframe."""

    uv_px: np.ndarray  # (L, 2) original image pixels of the keyframe camera
    depth_m: np.ndarray  # (L,) camera-frame depth
    height_ego_m: np.ndarray  # (L,) z in the ego frame of its sweep (ego origin on the ground in nuScenes)
    keyframe: np.ndarray  # (L,) int64 owner keyframe, non-decreasing
    has_lidar: np.ndarray  # (B,) bool: the keyframe's sample has a LIDAR_TOP record

    def __len__(self) -> int:
        return len(self.depth_m)


def read_lidar_bin(path: str | Path) -> np.ndarray:
    """(N, 5) float32 rows of a nuScenes `.pcd.bin` (x, y, z, intensity, ring; lidar frame), read-only and
    memory-mapped: the pages are the file cache's own, never copied (the array holds the map; unmapped with it)."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            size = os.fstat(f.fileno()).st_size
            if size % (4 * len(LIDAR_COLUMNS)):
                raise StarVLMError(f"{path}: {size} bytes is not a whole number of 5-float32 lidar points")
            if not size:
                return np.zeros((0, len(LIDAR_COLUMNS)), dtype="<f4")
            data = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
    except OSError as exc:
        raise StarVLMError(f"{path}: lidar sweep not readable ({exc.strerror or exc})") from None
    return np.frombuffer(data, dtype="<f4").reshape(-1, len(LIDAR_COLUMNS))


def _transform(m: np.ndarray, xyz: np.ndarray) -> np.ndarray:
    return xyz @ m[:3, :3].T + m[:3, 3]


def _carry_with_boxes(cam_m: np.ndarray, batch: KeyframeBatch, b: int, dt_to_sample_s: float,
                      dt_to_camera_s: float) -> np.ndarray:
    """(P, 3) camera-frame points inside keyframe b's boxes (taken dt_to_sample_s before the sample) moved by
    v * dt_to_camera_s. Candidates per box from one k-d tree of the points, then the exact box test on those pairs;
    boxes and velocities are turned into the camera frame, the points never leave it."""
    start, stop = np.searchsorted(batch.ann_keyframe, [b, b + 1])
    velocity = batch.ann_velocity_global_mps[start:stop]
    rows = start + np.flatnonzero(np.isfinite(velocity).all(axis=1) & (np.linalg.norm(velocity, axis=1) > 0))
    if not len(rows) or not len(cam_m):
        return cam_m
    rot_cg, t_cg = batch.camera_from_global[b][:3, :3], batch.camera_from_global[b][:3, 3]
    v_cam = batch.ann_velocity_global_mps[rows] @ rot_cg.T
    centre = (batch.ann_center_global_m[rows] - batch.ann_velocity_global_mps[rows] * dt_to_sample_s) @ rot_cg.T + t_cg
    rot = rot_cg @ batch.ann_rotation_global[rows]  # (M, 3, 3) box -> camera
    half = batch.ann_size_wlh_m[rows][:, [1, 0, 2]] / 2 + BOX_MARGIN_M  # (M, 3) along length, width, height
    near = cKDTree(cam_m, balanced_tree=False, compact_nodes=False).query_ball_point(centre, r=np.linalg.norm(half, axis=1))
    box = np.repeat(np.arange(len(rows)), [len(n) for n in near])
    point = np.fromiter(itertools.chain.from_iterable(near), dtype=np.int64, count=len(box))
    local = np.einsum("qj,qjk->qk", cam_m[point] - centre[box], rot[box])
    inside = np.all(np.abs(local) <= half[box], axis=1)
    point, box = point[inside], box[inside]
    first = np.unique(point, return_index=True)[1]  # a point inside two boxes moves with the first
    out = cam_m.copy()
    out[point[first]] += v_cam[box[first]] * dt_to_camera_s
    return out


def _near_view(raw: np.ndarray, cam_from_lidar: np.ndarray, intrinsic: np.ndarray, width_px: float,
               height_px: float, reach_m: float) -> np.ndarray:
    """The rows of a sweep (raw (P, 5) float32, lidar frame) that may lie within reach_m of the camera's view:
    inside the planes through the camera and the image's left, right, top and bottom edges (which together also
    leave out everything behind the camera), with CULL_SLACK_M to spare over the exact test; one compiled pass over
    the rows (`_rows_inside`), the plane sums in float64. Whole rows are copied, so their x, y, z transform to the
    same bits as in the full sweep."""
    k = intrinsic.astype(np.float64)
    lo_u, hi_u = -k[0, 2] / k[0, 0], (width_px - k[0, 2]) / k[0, 0]
    lo_v, hi_v = -k[1, 2] / k[1, 1], (height_px - k[1, 2]) / k[1, 1]
    x_row, y_row, z_row = (cam_from_lidar[i].astype(np.float64) for i in range(3))
    planes = np.stack([x_row - hi_u * z_row, lo_u * z_row - x_row,  # plane . (x, y, z, 1) <= bound: in view
                       y_row - hi_v * z_row, lo_v * z_row - y_row])
    bound = reach_m + CULL_SLACK_M - planes[:, 3]
    return _rows_inside(raw, np.ascontiguousarray(planes[:, :3]), bound)


@numba.njit(cache=True)
def _rows_inside(raw: np.ndarray, planes: np.ndarray, bound: np.ndarray) -> np.ndarray:
    """The rows of raw (P, C) whose x, y, z (columns 0-2) satisfy planes[j] . xyz <= bound[j] for every plane j,
    in order (a view of a (P, C) buffer)."""
    out = np.empty_like(raw)
    kept = 0
    for i in range(raw.shape[0]):
        x, y, z = np.float64(raw[i, 0]), np.float64(raw[i, 1]), np.float64(raw[i, 2])
        inside = True
        for j in range(planes.shape[0]):
            if x * planes[j, 0] + y * planes[j, 1] + z * planes[j, 2] > bound[j]:
                inside = False
                break
        if inside:
            out[kept] = raw[i]
            kept += 1
    return out[:kept]


def _in_frustum(cam_m: np.ndarray, intrinsic: np.ndarray, width_px: float, height_px: float,
                reach_m: float) -> np.ndarray:
    """(P,) bool: within reach_m of the camera's view frustum (in front of MIN_DEPTH_M, inside the image)."""
    z = cam_m[:, 2]
    lo_x, hi_x = -intrinsic[0, 2] / intrinsic[0, 0] * z, (width_px - intrinsic[0, 2]) / intrinsic[0, 0] * z
    lo_y, hi_y = -intrinsic[1, 2] / intrinsic[1, 1] * z, (height_px - intrinsic[1, 2]) / intrinsic[1, 1] * z
    return ((z > MIN_DEPTH_M - reach_m) & (cam_m[:, 0] >= lo_x - reach_m) & (cam_m[:, 0] <= hi_x + reach_m)
            & (cam_m[:, 1] >= lo_y - reach_m) & (cam_m[:, 1] <= hi_y + reach_m))


class LidarSource:
    """LIDAR_TOP sweeps of a devkit `NuScenes` handle, projected per batch (`project`); also the batch's earlier
    radar sweeps (`earlier_radar`), the other sweep evidence the filters read through the same tables."""

    def __init__(self, nusc: NuScenes, channel: str = LIDAR_CHANNEL):
        self.nusc, self.channel = nusc, channel

    def _chain(self, sample: dict, sweeps: int) -> list[dict]:
        sd = get_record(self.nusc, "sample_data", sample["data"][self.channel], f"sample {sample['token']}")
        chain = [sd]
        while len(chain) < sweeps and chain[-1]["prev"]:
            chain.append(get_record(self.nusc, "sample_data", chain[-1]["prev"], f"sample {sample['token']}"))
        return chain

    def earlier_radar(self, batch: KeyframeBatch, sweeps: int) -> RadarHistory:
        """Up to `sweeps` radar sweeps before each keyframe's radar sweep, global frame."""
        return earlier_sweeps(self.nusc, batch, sweeps)

    def project(self, batch: KeyframeBatch, sweeps: int = 1, move_with_boxes: bool = False) -> LidarBatch:
        """Every keyframe's lidar sweeps (keyframe sweep + sweeps - 1 earlier) in its keyframe camera."""
        jobs = []  # (keyframe, sample, camera time, sweep record): the table walk, then one vectorised pose pass
        for b, token in enumerate(batch.sample_tokens):
            sample = get_record(self.nusc, "sample", token, "a keyframe of the batch")
            if self.channel in sample["data"]:
                camera_us = get_record(self.nusc, "sample_data", batch.camera_tokens[b], f"sample {token}")["timestamp"]
                jobs += [(b, sample, camera_us, sd) for sd in self._chain(sample, sweeps)]
        has = np.zeros(len(batch), dtype=bool)
        has[[j[0] for j in jobs]] = True
        poses = [get_record(self.nusc, "ego_pose", j[3]["ego_pose_token"], f"sample_data {j[3]['token']}") for j in jobs]
        calibs = [get_record(self.nusc, "calibrated_sensor", j[3]["calibrated_sensor_token"],
                             f"sample_data {j[3]['token']}") for j in jobs]
        floats = lambda rows, key, n: np.array([r[key] for r in rows], dtype=float).reshape(-1, n)  # noqa: E731
        ego_from_lidar = transform_matrices(floats(calibs, "translation", 3), floats(calibs, "rotation", 4))
        global_from_ego = transform_matrices(floats(poses, "translation", 3), floats(poses, "rotation", 4))
        owner = np.array([j[0] for j in jobs], dtype=np.int64)
        cam_from_lidar = (batch.camera_from_global[owner] @ global_from_ego @ ego_from_lidar).astype(np.float32)
        uv, depth, height, counts = [], [], [], []
        for i, (b, sample, camera_us, sd) in enumerate(jobs):
            width, height_px = batch.image_size_px[b]
            intrinsic = batch.intrinsic[b].astype(np.float32)
            raw = read_lidar_bin(Path(self.nusc.dataroot) / sd["filename"])
            reach_m = CARRY_REACH_M if move_with_boxes else 0.0
            xyz = _near_view(raw, cam_from_lidar[i], intrinsic, width, height_px, reach_m)[:, :3]  # float32, sensor frame
            cam = _transform(cam_from_lidar[i], xyz)  # float32: ~10 um at 100 m
            z_ego = xyz @ ego_from_lidar[i, 2, :3].astype(np.float32) + np.float32(ego_from_lidar[i, 2, 3])
            if move_with_boxes:
                reach = _in_frustum(cam, intrinsic, width, height_px, CARRY_REACH_M)  # others never come in
                cam, z_ego = cam[reach], z_ego[reach]
                cam = _carry_with_boxes(cam, batch, b, 1e-6 * (sample["timestamp"] - sd["timestamp"]),
                                        1e-6 * (camera_us - sd["timestamp"]))
            front = cam[:, 2] > MIN_DEPTH_M
            cam, z_ego = cam.compress(front, axis=0), z_ego.compress(front)  # compress: the rows kept, in order
            pix = (cam @ intrinsic.T)[:, :2] / cam[:, 2:3]
            inside = (pix[:, 0] >= 0) & (pix[:, 0] < width) & (pix[:, 1] >= 0) & (pix[:, 1] < height_px)
            uv.append(pix.compress(inside, axis=0))
            depth.append(cam[:, 2].compress(inside))
            height.append(z_ego.compress(inside))
            counts.append(int(inside.sum()))
        cat = lambda parts, shape: np.concatenate(parts, dtype=np.float64) if parts else np.zeros(shape)  # noqa: E731
        return LidarBatch(cat(uv, (0, 2)), cat(depth, (0,)), cat(height, (0,)), np.repeat(owner, counts), has)
