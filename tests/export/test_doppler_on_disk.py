"""Doppler truth on disk against independent calculations from the other files of the dataset.

Static returns: the radial velocity the radar truth gives equals -(v_sensor . u), with the sensor velocity built
from finite differences of the ego poses (ego origin velocity + yaw rate x mount lever arm). Vehicle returns at
keyframes: (v_point - v_sensor) . u with v_point = v_box + omega x (p - c) from annotation_motion.json.
Then the measured value in the pcd, (x vx + y vy) / r, equals that truth within the radar's noise and its
0.25 m/s quantisation.
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from nuscenes.nuscenes import NuScenes
from nuscenes.utils.data_classes import RadarPointCloud
from pyquaternion import Quaternion

from simradar.export import layout
from simradar.world import KIND_SCENERY, KIND_VEHICLE


@pytest.fixture(scope="module")
def nusc(sim_dataset) -> NuScenes:
    return NuScenes(version="v1.0-sim", dataroot=str(sim_dataset), verbose=False)


def _yaw(q) -> float:
    return float(Quaternion(q).yaw_pitch_roll[0])


def _ego_velocity_fd(nusc: NuScenes, timestamp_us: int) -> tuple[np.ndarray, float]:
    """(velocity of the ego origin (3,) m/s, yaw rate rad/s) from the two ego poses closest around `timestamp_us`."""
    poses = sorted(nusc.ego_pose, key=lambda p: p["timestamp"])
    times = np.array([p["timestamp"] for p in poses])
    i = int(np.searchsorted(times, timestamp_us))
    before = poses[max(i - 1, 0)] if times[min(i, len(times) - 1)] >= timestamp_us else poses[i]
    after = next(p for p in poses[i:] if p["timestamp"] > timestamp_us) if times[-1] > timestamp_us else poses[-1]
    if before["timestamp"] == after["timestamp"]:
        before = poses[i - 2]
    dt = (after["timestamp"] - before["timestamp"]) * 1e-6
    velocity = (np.array(after["translation"]) - np.array(before["translation"])) / dt
    yaw_rate = np.angle(np.exp(1j * (_yaw(after["rotation"]) - _yaw(before["rotation"])))) / dt
    return velocity, float(yaw_rate)


def _radar_sweeps(nusc: NuScenes):
    for sd in nusc.sample_data:
        if sd["channel"] != "RADAR_FRONT":
            continue
        pose = nusc.get("ego_pose", sd["ego_pose_token"])
        calib = nusc.get("calibrated_sensor", sd["calibrated_sensor_token"])
        yield sd, pose, calib


def _to_global(points_radar: np.ndarray, pose: dict, calib: dict) -> np.ndarray:
    ego = points_radar @ Quaternion(calib["rotation"]).rotation_matrix.T + calib["translation"]
    return ego @ Quaternion(pose["rotation"]).rotation_matrix.T + pose["translation"]


def _sensor_state(nusc, sd, pose, calib) -> tuple[np.ndarray, np.ndarray]:
    """(sensor position (3,), sensor velocity (3,)) in the global frame, the velocity from ego-pose differences."""
    position = _to_global(np.zeros((1, 3)), pose, calib)[0]
    v_ego, yaw_rate = _ego_velocity_fd(nusc, sd["timestamp"])
    lever = position - np.array(pose["translation"])
    return position, v_ego + np.array([-yaw_rate * lever[1], yaw_rate * lever[0], 0.0])


def test_static_returns_doppler_against_ego_pose_differences(nusc, sim_dataset):
    errors = []
    for sd, pose, calib in _radar_sweeps(nusc):
        truth = np.load(sim_dataset / layout.radar_truth_path("RADAR_FRONT", sd["filename"]))
        static = truth["kind"] == KIND_SCENERY
        if not static.any():
            continue
        points = _to_global(truth["position_radar_m"][static], pose, calib)
        position, velocity = _sensor_state(nusc, sd, pose, calib)
        u = (points - position) / np.linalg.norm(points - position, axis=1, keepdims=True)
        errors.append(truth["radial_velocity_mps"][static] - (-(u @ velocity)))
    errors = np.concatenate(errors)
    assert len(errors) > 50
    # Euler traffic: the ego velocity is constant within a 1/15 s step; a pose difference across a step boundary
    # sees up to a * dt of change (hard IDM braking, ~6 m/s^2 over 1/15 s: 0.4 m/s).
    assert np.median(np.abs(errors)) < 0.03
    assert np.percentile(np.abs(errors), 95) < 0.15 and np.abs(errors).max() < 0.45


def test_vehicle_returns_doppler_against_annotated_body_motion(nusc, sim_dataset):
    motion = {m["sample_annotation_token"]: m for m in
              json.loads((sim_dataset / layout.annotation_motion_path("v1.0-sim")).read_text())}
    errors, measured_errors = [], []
    for sample in nusc.sample:
        sd = nusc.get("sample_data", sample["data"]["RADAR_FRONT"])
        pose = nusc.get("ego_pose", sd["ego_pose_token"])
        calib = nusc.get("calibrated_sensor", sd["calibrated_sensor_token"])
        truth = np.load(sim_dataset / layout.radar_truth_path("RADAR_FRONT", sd["filename"]))
        boxes = {nusc.get("instance", a["instance_token"])["token"]: a
                 for a in (nusc.get("sample_annotation", t) for t in sample["anns"])}
        position, v_sensor = _sensor_state(nusc, sd, pose, calib)
        dt_s = (sd["timestamp"] - sample["timestamp"]) * 1e-6
        for i in np.flatnonzero(truth["kind"] == KIND_VEHICLE):
            ann = boxes.get(str(truth["instance_token"][i]))
            if ann is None:
                continue
            m = motion[ann["token"]]
            v_box, omega = np.array(m["velocity_global_mps"]), m["yaw_rate_radps"]
            centre = np.array(ann["translation"]) + v_box * dt_s  # the box centre at the sweep time
            p = _to_global(truth["position_radar_m"][i : i + 1], pose, calib)[0]
            r = p - centre
            v_point = v_box + np.array([-omega * r[1], omega * r[0], 0.0])
            u = (p - position) / np.linalg.norm(p - position)
            errors.append(truth["radial_velocity_mps"][i] - (v_point - v_sensor) @ u)
        pc = RadarPointCloud.from_file(str(sim_dataset / sd["filename"]), invalid_states=list(range(18)),
                                       dynprop_states=list(range(8)), ambig_states=list(range(5)))
        x, y, vx, vy = pc.points[0], pc.points[1], pc.points[6], pc.points[7]
        if len(truth["kind"]):
            measured = (x * vx + y * vy) / np.hypot(x, y)
            measured_errors.append(measured - truth["radial_velocity_mps"])
    errors = np.array(errors)
    assert len(errors) > 10
    # The sweep is up to 38 ms from the sample: body acceleration over that time is the only difference.
    assert np.median(np.abs(errors)) < 0.05 and np.abs(errors).max() < 0.3
    measured_errors = np.concatenate(measured_errors)
    assert np.median(np.abs(measured_errors)) < 0.15  # 0.25 m/s quantisation (max 0.125) + velocity noise
