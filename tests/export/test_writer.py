"""SceneWriter + assembly on a hand-made scene: the 13 tables follow the nuScenes schema, chains are consistent,
the devkit loads the dataset and projects radar into every keyframe image."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from simradar.export import layout
from simradar.export.dataset import InstanceRegistry, assemble
from simradar.export.plan import plan_scene
from simradar.export.scene_writer import SceneWriter
from simradar.traffic.timeline import sensor_timestamps_us
import export_checks
import export_fakes as fakes


def write_fake_dataset(root: Path, **export) -> Path:
    config = fakes.small_config(**export)
    t0 = config.export.start_timestamp_us
    cam, radar = config.rig.camera, config.rig.radar
    plan = plan_scene(sensor_timestamps_us(t0, config.scene_seconds, cam.rate_hz, cam.phase_s),
                      sensor_timestamps_us(t0, config.scene_seconds, radar.rate_hz, radar.phase_s), config.export)
    writer = SceneWriter(root, config, 0, plan, InstanceRegistry())
    for t, sensor, i in plan.events():
        snap = fakes.snapshot(t, t0)
        if sensor == "camera":
            writer.camera_frame(i, snap, fakes.frame(config, snap, writer.instance_indices))
        else:
            writer.radar_sweep(i, snap, fakes.sweep(snap, i))
    writer.finish()
    assemble(root, config, 1)
    return root


@pytest.fixture(scope="module")
def fake_root(tmp_path_factory) -> Path:
    return write_fake_dataset(tmp_path_factory.mktemp("fake"))


def test_every_table_has_exactly_the_schema_fields(fake_root):
    export_checks.check_schema(fake_root)


def test_chains_and_pointers(fake_root):
    export_checks.check_chains(fake_root)


def test_annotations_attributes_and_radar_counts(fake_root):
    t = export_checks.tables(fake_root)
    attr = {r["token"]: r["name"] for r in t["attribute"]}
    cat = {r["token"]: r["name"] for r in t["category"]}
    inst = {r["token"]: r for r in t["instance"]}
    assert {cat[i["category_token"]] for i in inst.values()} == {"vehicle.car", "vehicle.truck"}
    for a in t["sample_annotation"]:
        names = [attr[x] for x in a["attribute_tokens"]]
        if a["instance_token"] == "car-token":
            assert names == ["vehicle.moving"] and a["num_radar_pts"] in (0, 1)
            assert a["size"] == [1.8, 4.5, 1.5] and a["rotation"] == [1.0, 0.0, 0.0, 0.0]
        else:
            assert names == ["vehicle.parked"] and a["num_radar_pts"] == 0
        assert a["visibility_token"] in {"1", "2", "3", "4"} and a["num_lidar_pts"] == 0
    motion = json.loads((fake_root / layout.annotation_motion_path("v1.0-sim")).read_text())
    assert len(motion) == len(t["sample_annotation"])
    by_token = {m["sample_annotation_token"]: m for m in motion}
    car = [by_token[a["token"]] for a in t["sample_annotation"] if a["instance_token"] == "car-token"]
    assert len(by_token) == len(motion) and car
    assert all(m["velocity_global_mps"] == [fakes.CAR_SPEED_MPS, 0.0, 0.0] and m["moving"] for m in car)


def test_truth_files(fake_root):
    t = export_checks.tables(fake_root)
    ego_motion = json.loads((fake_root / layout.ego_motion_path("v1.0-sim")).read_text())
    assert {m["sample_data_token"] for m in ego_motion} == {r["token"] for r in t["sample_data"]}
    assert all(m["velocity_ego_mps"] == [fakes.EGO_SPEED_MPS, 0.0, 0.0] for m in ego_motion)
    instances = json.loads((fake_root / layout.instances_path()).read_text())
    assert "car-token" in instances
    cam_tokens = {r["token"] for r in t["sample_data"] if r["fileformat"] == "jpg"}
    for r in t["sample_data"]:
        if r["fileformat"] == "pcd":
            with np.load(fake_root / layout.radar_truth_path("RADAR_FRONT", r["filename"])) as z:
                assert str(z["camera_token"]) in cam_tokens
                assert z["kind"].dtype == np.uint8 and z["position_radar_m"].shape == (len(z["kind"]), 3)
                # Clutter is never visible; the car's rear face (depth ~ 20 m < 40 m wall) is.
                assert not z["visible"][z["kind"] == 2].any()
                assert z["visible"][z["kind"] == 0].all()
        else:
            import cv2

            depth = cv2.imread(str(fake_root / layout.depth_truth_path("CAM_FRONT", r["filename"])), cv2.IMREAD_UNCHANGED)
            assert depth.dtype == np.uint16 and np.all(depth == 40 * 256)
            inst = cv2.imread(str(fake_root / layout.instance_truth_path("CAM_FRONT", r["filename"])), cv2.IMREAD_UNCHANGED)
            assert instances[int(inst[45, 80]) - 1] == "car-token" and inst[0, 0] == 0


def test_devkit_loads_and_projects_every_keyframe(fake_root):
    from nuscenes.nuscenes import NuScenes

    nusc = NuScenes(version="v1.0-sim", dataroot=str(fake_root), verbose=False)
    for sample in nusc.sample:
        points, coloring, image = nusc.explorer.map_pointcloud_to_image(
            sample["data"]["RADAR_FRONT"], sample["data"]["CAM_FRONT"])
        assert image.size == (160, 90)
        assert points.shape[0] == 3
    assert nusc.get("log", nusc.scene[0]["log_token"])["map_token"] == nusc.map[0]["token"]


def test_same_input_same_bytes(tmp_path, fake_root):
    other = write_fake_dataset(tmp_path / "again")
    files_a = sorted(p.relative_to(fake_root) for p in fake_root.rglob("*") if p.is_file())
    files_b = sorted(p.relative_to(other) for p in other.rglob("*") if p.is_file())
    assert files_a == files_b
    for rel in files_a:
        assert (fake_root / rel).read_bytes() == (other / rel).read_bytes(), rel
