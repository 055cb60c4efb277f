"""Frozen records of one keyframe as read from a nuScenes-format dataroot (real or simulated, the same code).

Transforms are (4, 4) homogeneous matrices named `<to>_from_<from>`; arrays are (N, d); times in microseconds.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RadarSweep:
    """One radar sample_data: its filtered points and the transforms at its own timestamp."""

    token: str
    path: str  # absolute path of the pcd
    timestamp_us: int
    points: np.ndarray  # (N, 18) float64, RADAR_COLUMNS order, radar frame (m, m/s)
    pcd_row: np.ndarray  # (N,) int64: row of each point in the pcd file
    ego_from_radar: np.ndarray  # (4, 4) calibrated_sensor
    global_from_ego: np.ndarray  # (4, 4) ego_pose at the sweep time


@dataclass(frozen=True)
class CameraFrame:
    """One camera sample_data with its calibration and ego pose."""

    token: str
    path: str  # absolute path of the jpg
    timestamp_us: int
    width_px: int
    height_px: int
    intrinsic: np.ndarray  # (3, 3) camera_intrinsic, pixels
    ego_from_camera: np.ndarray  # (4, 4) calibrated_sensor
    global_from_ego: np.ndarray  # (4, 4) ego_pose at the frame time


@dataclass(frozen=True)
class Annotations:
    """The sample's 3D boxes (global frame), one row per sample_annotation kept by the category filter."""

    tokens: tuple[str, ...]
    instance_tokens: tuple[str, ...]
    categories: tuple[str, ...]
    attributes: tuple[tuple[str, ...], ...]  # attribute names per box
    center_global_m: np.ndarray  # (M, 3)
    size_wlh_m: np.ndarray  # (M, 3) width, length, height
    rotation_global: np.ndarray  # (M, 3, 3) box -> global
    velocity_global_mps: np.ndarray  # (M, 3) devkit box_velocity (finite differences); NaN where unknown


@dataclass(frozen=True)
class KeyframeRecord:
    """Everything the pipeline needs about one sample."""

    scene_token: str
    scene_name: str
    sample_token: str
    timestamp_us: int
    camera: CameraFrame  # the keyframe camera
    frames: tuple[CameraFrame, ...]  # K temporal frames, oldest first; frames[-1] is `camera`
    sweeps: tuple[RadarSweep, ...]  # keyframe sweep first, then earlier sweeps
    annotations: Annotations
    ego_velocity_ego_mps: np.ndarray  # (3,) ego-frame-origin velocity at the camera time, ego frame
    ego_velocity_source: str  # "poses" | "can_bus"
    camera_velocity_global_mps: np.ndarray  # (3,) camera-origin velocity at the camera time, global frame
