"""A hand-built dataroot fragment: the tables and truth files `truth_for_qa_records` reads, with closed-form values.

Ego at the global origin, identity orientation, velocity (10, 0, 0) m/s, yaw rate 0.1 rad/s; camera at (1.7, 0, 1.5)
in the ego frame; one box centred at (21.7, 5, 1) m, size w, l, h = (2, 4, 2) m, velocity (5, 0, 0) m/s.
"""
import json
from pathlib import Path

import numpy as np

VERSION = "v1.0-sim"
IDENTITY = [1.0, 0.0, 0.0, 0.0]


def write_json(path: Path, value) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(value))


def radar_truth_arrays() -> dict[str, np.ndarray]:
    return {
        "position_radar_m": np.array([[10.0, 0.0, 0.5], [20.0, 2.0, 0.1], [30.0, -1.0, 0.0]]),
        "radial_velocity_mps": np.array([-10.0, -4.5, 1.25]),
        "radial_velocity_comp_mps": np.array([0.0, 5.0, 11.0]),
        "kind": np.array([1, 0, 3], dtype=np.uint8),
        "instance_token": np.array(["", "inst-a", ""]),
        "moving": np.array([False, True, False]),
        "visible": np.array([True, True, False]),
        "camera_token": np.array("cam-sd"),
    }


def build(root: Path) -> Path:
    tables = root / VERSION
    write_json(tables / "sensor.json", [{"token": "s-cam", "channel": "CAM_FRONT", "modality": "camera"},
                                        {"token": "s-rad", "channel": "RADAR_FRONT", "modality": "radar"}])
    write_json(tables / "calibrated_sensor.json", [
        {"token": "cs-cam", "sensor_token": "s-cam", "translation": [1.7, 0.0, 1.5], "rotation": IDENTITY,
         "camera_intrinsic": [[1000, 0, 800], [0, 1000, 450], [0, 0, 1]]},
        {"token": "cs-rad", "sensor_token": "s-rad", "translation": [3.4, 0.0, 0.5], "rotation": IDENTITY,
         "camera_intrinsic": []}])
    write_json(tables / "ego_pose.json", [{"token": "ep", "translation": [0, 0, 0], "rotation": IDENTITY,
                                           "timestamp": 1000}])
    write_json(tables / "sample_data.json", [
        {"token": "cam-sd", "ego_pose_token": "ep", "calibrated_sensor_token": "cs-cam", "timestamp": 1000,
         "filename": "samples/CAM_FRONT/log__CAM_FRONT__1000.jpg"},
        {"token": "rad-sd", "ego_pose_token": "ep", "calibrated_sensor_token": "cs-rad", "timestamp": 1000,
         "filename": "samples/RADAR_FRONT/log__RADAR_FRONT__1000.pcd"}])
    write_json(tables / "sample_annotation.json", [
        {"token": "ann-a", "sample_token": "smp", "instance_token": "inst-a", "translation": [21.7, 5.0, 1.0],
         "size": [2.0, 4.0, 2.0], "rotation": IDENTITY}])
    truth = root / "truth"
    (truth / "RADAR_FRONT").mkdir(parents=True)
    np.savez(truth / "RADAR_FRONT" / "log__RADAR_FRONT__1000.npz", **radar_truth_arrays())
    write_json(truth / VERSION / "ego_motion.json", [
        {"sample_data_token": "cam-sd", "timestamp": 1000, "velocity_ego_mps": [10.0, 0.0, 0.0], "speed_mps": 10.0,
         "yaw_rate_radps": 0.1}])
    write_json(truth / VERSION / "annotation_motion.json", [
        {"sample_annotation_token": "ann-a", "velocity_global_mps": [5.0, 0.0, 0.0], "yaw_rate_radps": 0.0,
         "moving": True}])
    write_json(truth / "instances.json", ["inst-a", "scenery/guardrail-0"])
    return root


def records() -> list[dict]:
    base = {"sample_token": "smp", "camera_token": "cam-sd"}
    return [
        {**base, "id": "r/1/rv", "task": "radial_velocity", "source": "radar", "radar_token": "rad-sd",
         "point_index": 1},
        {**base, "id": "r/2/m", "task": "motion", "source": "radar", "radar_token": "rad-sd", "point_index": 2},
        {**base, "id": "r/1/m", "task": "motion", "source": "radar", "radar_token": "rad-sd", "point_index": 1},
        {**base, "id": "a/rv", "task": "radial_velocity", "source": "anno", "instance_token": "inst-a"},
        {**base, "id": "a/m", "task": "motion", "source": "anno", "instance_token": "inst-a"},
        {**base, "id": "e", "task": "ego_velocity", "source": "ego"},
    ]
