"""`FilterInputs`: the one typed input of every radar occlusion filter, for a whole `KeyframeBatch` at once.

Holds the projected radar points (pixels, depth, owner keyframe and sweep, pcd rows) and derives on first use what
some filters need: camera- and global-frame positions, the compensated radial velocity, point x box pairs of the
same keyframe, and the lidar sweeps of the batch projected into each keyframe camera (loaded lazily, once per
setting, through `star_vlm.data.lidar.LidarSource`); `memo` keeps the steps several filters share.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from star_vlm.data.batch import KeyframeBatch
from star_vlm.data.lidar import LidarBatch, LidarSource
from star_vlm.data.radar_history import RadarHistory
from star_vlm.data.pcd import COL
from star_vlm.errors import StarVLMError


@dataclass(frozen=True)
class FilterInputs:
    """N projected radar points of a batch; `point_sweep` indexes the batch's sweeps (rows of `camera_from_radar`)."""

    batch: KeyframeBatch
    uv_px: np.ndarray  # (N, 2) original image pixels
    depth_m: np.ndarray  # (N,) camera-frame depth
    keyframe: np.ndarray  # (N,) int64 owner keyframe, non-decreasing
    points: np.ndarray  # (N, 18) radar-frame pcd rows (RADAR_COLUMNS)
    point_sweep: np.ndarray  # (N,) int64 row of the batch's sweeps
    lidar_source: LidarSource | None = None
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __len__(self) -> int:
        return len(self.depth_m)

    @cached_property
    def camera_xyz_m(self) -> np.ndarray:
        """(N, 3) the pcd point (z as in the pcd) in the keyframe camera frame."""
        m = self.batch.camera_from_radar[self.point_sweep]
        return np.einsum("nij,nj->ni", m[:, :3, :3], self.points[:, :3]) + m[:, :3, 3]

    @cached_property
    def global_from_radar(self) -> np.ndarray:
        """(N, 4, 4) radar frame at the sweep time -> global, per point."""
        cam_from_global = self.batch.camera_from_global[self.keyframe]
        rot_t = cam_from_global[:, :3, :3].transpose(0, 2, 1)
        global_from_cam = np.zeros_like(cam_from_global)
        global_from_cam[:, :3, :3] = rot_t
        global_from_cam[:, :3, 3] = -np.einsum("nij,nj->ni", rot_t, cam_from_global[:, :3, 3])
        global_from_cam[:, 3, 3] = 1.0
        return global_from_cam @ self.batch.camera_from_radar[self.point_sweep]

    @cached_property
    def global_xyz_m(self) -> np.ndarray:
        """(N, 3) the pcd point in the global frame."""
        m = self.global_from_radar
        return np.einsum("nij,nj->ni", m[:, :3, :3], self.points[:, :3]) + m[:, :3, 3]

    @cached_property
    def radial_unit_radar(self) -> np.ndarray:
        """(N, 2) unit vector radar -> point in the radar's x-y plane."""
        xy = self.points[:, :2]
        r = np.linalg.norm(xy, axis=1, keepdims=True)
        return np.divide(xy, r, out=np.zeros_like(xy), where=r > 0)

    @cached_property
    def radial_velocity_comp_mps(self) -> np.ndarray:
        """(N,) ego-motion compensated radial velocity (vx_comp, vy_comp) . u, + = receding."""
        v = self.points[:, [COL["vx_comp"], COL["vy_comp"]]]
        return np.sum(v * self.radial_unit_radar, axis=1)

    @cached_property
    def range_m(self) -> np.ndarray:
        """(N,) radar range in the radar's x-y plane."""
        return np.linalg.norm(self.points[:, :2], axis=1)

    @cached_property
    def box_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """(point, annotation) index pairs: every point with every annotation of its own keyframe."""
        box_start = np.searchsorted(self.batch.ann_keyframe, np.arange(len(self.batch) + 1))
        count = np.diff(box_start)[self.keyframe]
        point = np.repeat(np.arange(len(self)), count)
        first = np.repeat(np.cumsum(count) - count, count)
        box = box_start[self.keyframe][point] + np.arange(len(point)) - first
        return point, box

    def memo(self, key: tuple, compute: Callable[[], object]):
        """compute() once per key on these inputs: a step that several filters share (e.g. `boxes` inside
        `combined` and `lidar_surface`); callers must not modify what it returns."""
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]

    def earlier_radar(self, sweeps: int) -> RadarHistory:
        """Up to `sweeps` earlier radar sweeps per keyframe, global frame (cached per count)."""
        if self.lidar_source is None:
            raise StarVLMError("this radar filter needs the earlier radar sweeps, but the pipeline was given no "
                               "sweep source (pass lidar=LidarSource(nusc) to radar_queries_batch)")
        key = ("radar", sweeps)
        if key not in self._cache:
            self._cache[key] = self.lidar_source.earlier_radar(self.batch, sweeps)
        return self._cache[key]

    def lidar(self, sweeps: int, move_with_boxes: bool) -> LidarBatch:
        """The batch's LIDAR_TOP sweeps in each keyframe camera (cached per setting)."""
        if self.lidar_source is None:
            raise StarVLMError("this radar filter needs the LIDAR_TOP sweeps, but the pipeline was given no lidar "
                               "source (pass lidar=LidarSource(nusc) to radar_queries_batch)")
        key = (sweeps, move_with_boxes)
        if key not in self._cache:
            self._cache[key] = self.lidar_source.project(self.batch, sweeps, move_with_boxes)
        return self._cache[key]
