"""End to end: `simradar generate` output read with the nuScenes devkit and held against independent geometry."""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from nuscenes.nuscenes import NuScenes
from nuscenes.utils.geometry_utils import view_points
from pyquaternion import Quaternion

import export_checks
from simradar.cli import main
from simradar.config import DEFAULT_CONFIG
from simradar.export import layout
from simradar.world import KIND_CLUTTER, KIND_GHOST, KIND_SCENERY

# A small camera (nuScenes intrinsics scaled by 1/5) keeps the byte-identity and resume runs fast.
SMALL = ["--scenes", "2", "--seconds", "1.0", "--seed", "11", "--no-progress",
         "--set", "rig.camera.width_px=320", "--set", "rig.camera.height_px=180",
         "--set", "rig.camera.fx_px=253.2834", "--set", "rig.camera.fy_px=253.2834",
         "--set", "rig.camera.cx_px=163.2534", "--set", "rig.camera.cy_px=98.3014"]


# Pixel positions computed from the tables (6-decimal poses) agree with the writer's to well under this (px).
PIXEL_SLACK = 0.02


def _generate(out: Path, *extra: str) -> int:
    return main(["generate", "--config", str(DEFAULT_CONFIG), "--out", str(out), *SMALL, *extra])


def _digest(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def _matrix(record: dict) -> np.ndarray:
    """4x4 child -> parent transform of a nuScenes translation + rotation record."""
    m = np.eye(4)
    m[:3, :3] = Quaternion(record["rotation"]).rotation_matrix
    m[:3, 3] = record["translation"]
    return m


@pytest.fixture(scope="module")
def nusc(sim_dataset) -> NuScenes:
    return NuScenes(version="v1.0-sim", dataroot=str(sim_dataset), verbose=False)


def test_devkit_loads_and_projects_radar_into_every_keyframe(nusc):
    assert len(nusc.sample) == 4  # 2 s at 2 Hz
    for sample in nusc.sample:
        points, _, image = nusc.explorer.map_pointcloud_to_image(sample["data"]["RADAR_FRONT"], sample["data"]["CAM_FRONT"])
        assert image.size == (1600, 900) and points.shape[0] == 3 and points.shape[1] > 0
        assert sample["anns"]


def test_tables_follow_the_schema(sim_dataset):
    export_checks.check_schema(sim_dataset)
    export_checks.check_chains(sim_dataset)
    manifest = json.loads((sim_dataset / layout.manifest_path()).read_text())
    assert manifest["complete"] and manifest["seed"] == 7 and manifest["config"]["scene_seconds"] == 2.0


def test_visible_truth_of_static_points_against_the_written_depth_map(nusc, sim_dataset):
    """Static scenery points through files only: radar -> ego(t_radar) -> global -> ego(t_camera) -> camera."""
    export = json.loads((sim_dataset / layout.manifest_path()).read_text())["config"]["export"]
    tol = (export["visibility_tolerance_m"], export["visibility_tolerance_rel"])
    checked = 0
    cams = {r["token"]: r for r in nusc.sample_data if r["fileformat"] == "jpg"}
    for sd in nusc.sample_data:
        if sd["channel"] != "RADAR_FRONT":
            continue
        truth = np.load(sim_dataset / layout.radar_truth_path("RADAR_FRONT", sd["filename"]))
        assert not truth["visible"][np.isin(truth["kind"], [KIND_CLUTTER, KIND_GHOST])].any()
        cam = cams[str(truth["camera_token"])]
        static = truth["kind"] == KIND_SCENERY
        m = (np.linalg.inv(_matrix(nusc.get("calibrated_sensor", cam["calibrated_sensor_token"])))
             @ np.linalg.inv(_matrix(nusc.get("ego_pose", cam["ego_pose_token"])))
             @ _matrix(nusc.get("ego_pose", sd["ego_pose_token"]))
             @ _matrix(nusc.get("calibrated_sensor", sd["calibrated_sensor_token"])))
        p = m[:3, :3] @ truth["position_radar_m"][static].T + m[:3, 3:4]
        intrinsic = np.array(nusc.get("calibrated_sensor", cam["calibrated_sensor_token"])["camera_intrinsic"])
        uv = view_points(p, intrinsic, normalize=True)[:2]
        depth_png = cv2.imread(str(sim_dataset / layout.depth_truth_path("CAM_FRONT", cam["filename"])), cv2.IMREAD_UNCHANGED)
        # 1/512 m is the PNG quantisation; stay clear of the tolerance edge by 1 cm.
        margin = tol[0] + tol[1] * p[2]
        # The tables hold poses to 6 decimals, so this chain places a point to about 0.01 px of where the writer
        # did: a point that near a pixel edge may be in either pixel, and is clear only if it is clear in both.
        fronts, behinds, insides = [], [], []
        for du, dv in [(-PIXEL_SLACK, -PIXEL_SLACK), (-PIXEL_SLACK, PIXEL_SLACK), (PIXEL_SLACK, -PIXEL_SLACK),
                       (PIXEL_SLACK, PIXEL_SLACK)]:
            col, row = np.floor(uv + np.array([[0.5 + du], [0.5 + dv]])).astype(int)
            inside = (p[2] > 0.05) & (col >= 0) & (col < 1600) & (row >= 0) & (row < 900)
            surface = np.zeros(len(col))
            surface[inside] = depth_png[row[inside], col[inside]] / 256.0
            fronts.append(inside & ((surface == 0) | (p[2] <= surface + margin - 0.01)))
            behinds.append(inside & (surface > 0) & (p[2] > surface + margin + 0.01))
            insides.append(inside)
        clear_front, clear_behind = np.logical_and.reduce(fronts), np.logical_and.reduce(behinds)
        vis = truth["visible"][static]
        assert vis[clear_front].all() and not vis[clear_behind].any() and not vis[~np.logical_or.reduce(insides)].any()
        checked += int(clear_front.sum() + clear_behind.sum())
    assert checked > 100


def _boxes_at_camera_time(nusc, sim_dataset, cam: dict, sample: dict) -> list:
    """The sample's annotation boxes in the camera frame. Annotations are at the sample time (the lidar keyframe,
    as nuScenes; the image is ~37 ms earlier): each box is first moved to the image time with its true motion."""
    motion = {m["sample_annotation_token"]: m for m in
              json.loads((sim_dataset / layout.annotation_motion_path("v1.0-sim")).read_text())}
    dt_s = (cam["timestamp"] - sample["timestamp"]) * 1e-6
    pose = nusc.get("ego_pose", cam["ego_pose_token"])
    cs = nusc.get("calibrated_sensor", cam["calibrated_sensor_token"])
    boxes = []
    for token in sample["anns"]:
        box = nusc.get_box(token)
        box.orientation = Quaternion(axis=[0, 0, 1], angle=motion[token]["yaw_rate_radps"] * dt_s) * box.orientation
        box.translate(np.asarray(motion[token]["velocity_global_mps"]) * dt_s)
        box.translate(-np.asarray(pose["translation"]))
        box.rotate(Quaternion(pose["rotation"]).inverse)
        box.translate(-np.asarray(cs["translation"]))
        box.rotate(Quaternion(cs["rotation"]).inverse)
        boxes.append(box)
    return boxes


def test_projected_box_corners_contain_the_instance_pixels(nusc, sim_dataset):
    instances = json.loads((sim_dataset / layout.instances_path()).read_text())
    seen = 0
    for sample in nusc.sample:
        cam = nusc.get("sample_data", sample["data"]["CAM_FRONT"])
        inst = cv2.imread(str(sim_dataset / layout.instance_truth_path("CAM_FRONT", cam["filename"])), cv2.IMREAD_UNCHANGED)
        intrinsic = np.array(nusc.get("calibrated_sensor", cam["calibrated_sensor_token"])["camera_intrinsic"])
        for box in _boxes_at_camera_time(nusc, sim_dataset, cam, sample):
            ann = nusc.get("sample_annotation", box.token)
            index = instances.index(ann["instance_token"]) + 1
            rows, cols = np.nonzero(inst == index)
            if len(rows) == 0:
                assert ann["visibility_token"] == "1"
                continue
            corners = box.corners()
            if not (corners[2] > 0).all():  # partly behind the camera (the devkit's get_sample_data drops it too)
                continue
            uv = view_points(corners, intrinsic, normalize=True)[:2]
            assert cols.min() >= uv[0].min() - 1.0 and cols.max() <= uv[0].max() + 1.0
            assert rows.min() >= uv[1].min() - 1.0 and rows.max() <= uv[1].max() + 1.0
            seen += 1
    assert seen > 5


def test_num_radar_pts_counts_the_keyframe_sweep(nusc, sim_dataset):
    for sample in nusc.sample:
        radar = nusc.get("sample_data", sample["data"]["RADAR_FRONT"])
        truth = np.load(sim_dataset / layout.radar_truth_path("RADAR_FRONT", radar["filename"]))
        for token in sample["anns"]:
            ann = nusc.get("sample_annotation", token)
            assert ann["num_radar_pts"] == int((truth["instance_token"] == ann["instance_token"]).sum())


def test_ego_motion_truth_matches_finite_differences_of_poses(nusc, sim_dataset):
    motion = {m["sample_data_token"]: m for m in
              json.loads((sim_dataset / layout.ego_motion_path("v1.0-sim")).read_text())}
    assert set(motion) == {r["token"] for r in nusc.sample_data}
    cams = sorted((r for r in nusc.sample_data if r["fileformat"] == "jpg"), key=lambda r: r["timestamp"])
    for a, b in zip(cams, cams[1:]):
        pa, pb = nusc.get("ego_pose", a["ego_pose_token"]), nusc.get("ego_pose", b["ego_pose_token"])
        dt = (b["timestamp"] - a["timestamp"]) * 1e-6
        speed_fd = np.linalg.norm(np.subtract(pb["translation"], pa["translation"])) / dt
        mean_speed = 0.5 * (motion[a["token"]]["speed_mps"] + motion[b["token"]]["speed_mps"])
        # Euler traffic steps give piecewise-constant velocity: jumps of at most a_max * dt_sim (~0.2 m/s) per step.
        assert speed_fd == pytest.approx(mean_speed, abs=0.25)


def test_same_seed_gives_identical_bytes(tmp_path):
    assert _generate(tmp_path / "a") == 0
    assert _generate(tmp_path / "b") == 0
    a, b = _digest(tmp_path / "a"), _digest(tmp_path / "b")
    assert a == b and len(a) > 100


class _Interrupt(Exception):
    pass


def test_interrupted_run_resumes_to_identical_bytes(tmp_path, monkeypatch):
    import simradar.camera.render as render

    assert _generate(tmp_path / "clean") == 0
    real, calls = render.render_frame, []

    def dying(*args, **kwargs):
        calls.append(1)
        if len(calls) == 17:  # in the middle of the second scene (12 frames per scene)
            raise _Interrupt()
        return real(*args, **kwargs)

    monkeypatch.setattr(render, "render_frame", dying)
    with pytest.raises(_Interrupt):
        _generate(tmp_path / "cut")
    monkeypatch.setattr(render, "render_frame", real)
    cut = tmp_path / "cut"
    assert (cut / layout.fragment_path(0)).is_file() and not (cut / layout.fragment_path(1)).exists()
    assert not (cut / "v1.0-sim").exists()  # tables only appear once every scene is finished
    assert not json.loads((cut / layout.manifest_path()).read_text())["complete"]
    assert _generate(cut) == 2  # occupied without --resume
    assert _generate(cut, "--resume") == 0
    assert _digest(cut) == _digest(tmp_path / "clean")
    assert _generate(cut, "--resume", "--set", "export.jpeg_quality=50") == 2  # another config cannot resume it
    assert _digest(cut) == _digest(tmp_path / "clean")
