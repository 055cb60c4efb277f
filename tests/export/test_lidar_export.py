"""LIDAR_TOP in a generated dataset, read back through files and the nuScenes devkit: keyframes timed as nuScenes,
`.pcd.bin` files and their truth, num_lidar_pts against the devkit's own box test, the devkit's renderers, and a
run with the lidar off that writes nothing lidar."""
from __future__ import annotations

import json

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from nuscenes.nuscenes import NuScenes  # noqa: E402
from nuscenes.utils.data_classes import LidarPointCloud  # noqa: E402
from nuscenes.utils.geometry_utils import points_in_box  # noqa: E402
from pyquaternion import Quaternion  # noqa: E402

import export_checks  # noqa: E402
from simradar.cli import main  # noqa: E402
from simradar.config import DEFAULT_CONFIG  # noqa: E402
from simradar.export import layout  # noqa: E402
from simradar.world import KIND_NO_RETURN, KIND_SCENERY, KIND_VEHICLE  # noqa: E402


@pytest.fixture(scope="module")
def nusc(sim_dataset) -> NuScenes:
    return NuScenes(version="v1.0-sim", dataroot=str(sim_dataset), verbose=False)


@pytest.fixture
def devkit_map_fix(monkeypatch):
    """nuscenes-devkit 1.2.0's ego-centric map underlay calls int() on 1-element arrays, which numpy >= 2.3 refuses
    (on real nuScenes too): give its crop the scalars it expects. Nothing else of the devkit is touched."""
    from nuscenes.utils.map_mask import MapMask

    original = MapMask.to_pixel_coords

    def scalar_coords(self, x, y):
        px, py = original(self, x, y)
        return (px[0], py[0]) if np.ndim(x) == 0 else (px, py)

    monkeypatch.setattr(MapMask, "to_pixel_coords", scalar_coords)


def _lidar_rows(nusc):
    return sorted((r for r in nusc.sample_data if r["channel"] == "LIDAR_TOP"), key=lambda r: r["timestamp"])


def test_every_sample_has_a_lidar_keyframe_whose_time_is_the_samples(nusc):
    rows = _lidar_rows(nusc)
    assert len(rows) == 39 and np.all(np.diff([r["timestamp"] for r in rows]) == 50_000)  # 20 Hz, 0.05-1.95 s
    lead_us = 37_500  # the head looks forward a quarter turn after it starts on the ego's left (nuScenes mount)
    for sample in nusc.sample:
        lidar = nusc.get("sample_data", sample["data"]["LIDAR_TOP"])
        camera = nusc.get("sample_data", sample["data"]["CAM_FRONT"])
        assert lidar["is_key_frame"] and lidar["fileformat"] == "pcd" and lidar["timestamp"] == sample["timestamp"]
        assert lidar["filename"].startswith("samples/LIDAR_TOP/") and lidar["filename"].endswith(".pcd.bin")
        assert abs(camera["timestamp"] - (lidar["timestamp"] - lead_us)) <= 1e6 / 12 / 2  # nearest camera frame
    sensor = {r["channel"]: r for r in nusc.sensor}["LIDAR_TOP"]
    calib = [c for c in nusc.calibrated_sensor if c["sensor_token"] == sensor["token"]]
    assert sensor["modality"] == "lidar" and len(calib) == 1 and calib[0]["camera_intrinsic"] == []
    np.testing.assert_allclose(calib[0]["translation"], [0.943713, 0.0, 1.84023])  # n015 LIDAR_TOP record
    np.testing.assert_allclose(calib[0]["rotation"], [0.7077955119163518, -0.006492242056004365,
                                                      0.010646214713995808, -0.7063073142877817], atol=1e-6)


def test_pcd_bin_files_and_their_truth(nusc, sim_dataset):
    instances = set(json.loads((sim_dataset / layout.instances_path()).read_text()))
    for row in _lidar_rows(nusc)[::7]:
        points = np.fromfile(sim_dataset / row["filename"], dtype="<f4").reshape(-1, 5)
        with np.load(sim_dataset / layout.lidar_truth_path("LIDAR_TOP", row["filename"])) as z:
            assert list(z.files) == ["range_m", "kind", "instance", "instance_ids"]
            kind, range_m, instance, ids = z["kind"], z["range_m"], z["instance"], z["instance_ids"]
        n = len(points)
        assert n % 32 == 0 and 1075 <= n // 32 <= 1095 and len(kind) == n
        assert np.array_equal(points[:, 4], np.tile(np.arange(32, dtype=np.float32), n // 32))
        empty = kind == KIND_NO_RETURN
        assert ((range_m == 0) == empty).all() and (points[empty, 3] == 0).all()
        on_body = np.isin(kind, [KIND_VEHICLE, KIND_SCENERY])
        assert ((instance > 0) == on_body).all() and set(ids[instance[on_body] - 1]) <= instances
        vehicle_ids = ids[instance[kind == KIND_VEHICLE] - 1]
        assert not any(i.startswith("scenery/") for i in vehicle_ids)
        assert (range_m[~empty] <= 100.0).all() and np.abs(points[~empty, :3]).max() <= 101.0


def test_num_lidar_pts_equals_the_devkit_count_of_points_in_each_box(nusc, sim_dataset):
    checked = 0
    for sample in nusc.sample:
        sd = nusc.get("sample_data", sample["data"]["LIDAR_TOP"])
        cloud = LidarPointCloud.from_file(str(sim_dataset / sd["filename"]))
        cs = nusc.get("calibrated_sensor", sd["calibrated_sensor_token"])
        pose = nusc.get("ego_pose", sd["ego_pose_token"])
        cloud.rotate(Quaternion(cs["rotation"]).rotation_matrix)  # sensor -> ego
        cloud.translate(np.array(cs["translation"]))
        cloud.rotate(Quaternion(pose["rotation"]).rotation_matrix)  # ego -> global
        cloud.translate(np.array(pose["translation"]))
        for token in sample["anns"]:
            ann = nusc.get("sample_annotation", token)
            count = int(points_in_box(nusc.get_box(token), cloud.points[:3].astype(float)).sum())
            assert abs(ann["num_lidar_pts"] - count) <= max(1, 0.01 * count)  # float32 points on box faces
            checked += count > 0
    assert checked >= 4


def test_lidar_projects_into_the_keyframe_image(nusc):
    for sample in nusc.sample:
        points, depth, image = nusc.explorer.map_pointcloud_to_image(sample["data"]["LIDAR_TOP"],
                                                                     sample["data"]["CAM_FRONT"])
        assert image.size == (1600, 900) and points.shape[0] == 3 and points.shape[1] > 1000
        assert depth.min() >= 1.0  # the devkit's min_dist


def test_devkit_renderers_run_on_the_simulated_export(nusc, tmp_path, devkit_map_fix):
    import matplotlib.pyplot as plt

    sample = nusc.sample[1]
    outputs = [tmp_path / "sample.png"]
    nusc.render_sample(sample["token"], out_path=str(outputs[0]), verbose=False)
    for channel in ("CAM_FRONT", "RADAR_FRONT", "LIDAR_TOP"):
        outputs.append(tmp_path / f"{channel}.png")
        nusc.render_sample_data(sample["data"][channel], out_path=str(outputs[-1]), verbose=False)
    annotation = max(sample["anns"], key=lambda t: nusc.get("sample_annotation", t)["num_lidar_pts"])
    outputs.append(tmp_path / "annotation.png")
    nusc.render_annotation(annotation, out_path=str(outputs[-1]))
    plt.close("all")
    assert all(p.stat().st_size > 10_000 for p in outputs)


SMALL = ["--scenes", "1", "--seconds", "1.0", "--seed", "5", "--no-progress",
         "--set", "rig.camera.width_px=320", "--set", "rig.camera.height_px=180",
         "--set", "rig.camera.fx_px=253.2834", "--set", "rig.camera.fy_px=253.2834",
         "--set", "rig.camera.cx_px=163.2534", "--set", "rig.camera.cy_px=98.3014"]


def test_lidar_off_writes_nothing_lidar(tmp_path):
    root = tmp_path / "off"
    assert main(["generate", "--config", str(DEFAULT_CONFIG), "--out", str(root), *SMALL,
                 "--set", "rig.lidar.enabled=false"]) == 0
    assert not [p for p in root.rglob("*") if "LIDAR" in str(p)]
    sensors = json.loads((root / "v1.0-sim" / "sensor.json").read_text())
    assert [s["channel"] for s in sensors] == ["CAM_FRONT", "RADAR_FRONT"]
    assert "lidar" not in json.loads((root / layout.manifest_path()).read_text())["config"]["rig"]
    annotations = json.loads((root / "v1.0-sim" / "sample_annotation.json").read_text())
    assert annotations and all(a["num_lidar_pts"] == 0 for a in annotations)
    samples = json.loads((root / "v1.0-sim" / "sample.json").read_text())
    cameras = {r["timestamp"] for r in json.loads((root / "v1.0-sim" / "sample_data.json").read_text())
               if r["is_key_frame"] and r["fileformat"] == "jpg"}
    assert {s["timestamp"] for s in samples} == cameras  # without a lidar the samples follow the camera


@pytest.mark.parametrize("before", [0, 2])
def test_keyframes_and_previous_lidar_sweeps_chain_and_load_in_the_devkit(tmp_path, before):
    """Only each keyframe sweep and the `before` sweeps ahead of it are written, every one 50 ms (one revolution)
    after the previous sweep of its group; the chains link the written rows and the devkit reads every sweep."""
    root = tmp_path / "kp"
    assert main(["generate", "--config", str(DEFAULT_CONFIG), "--out", str(root), *SMALL,
                 "--set", "export.lidar_sweeps=keyframes_and_previous",
                 "--set", f"export.lidar_sweeps_before_keyframe={before}"]) == 0
    export_checks.check_schema(root)
    export_checks.check_chains(root)
    nusc = NuScenes(version="v1.0-sim", dataroot=str(root), verbose=False)
    lidar = sorted((r for r in nusc.sample_data if r["channel"] == "LIDAR_TOP"), key=lambda r: r["timestamp"])
    keys = [r for r in lidar if r["is_key_frame"]]
    assert [r["timestamp"] for r in keys] == sorted(s["timestamp"] for s in nusc.sample)
    # 1 s at 2 Hz: 2 keyframes; before each, `before` sweeps (fewer only where the scene's first sweep comes sooner).
    first_us = lidar[0]["timestamp"]
    expected = {k["timestamp"] - 50_000 * i for k in keys for i in range(before + 1)}
    assert {r["timestamp"] for r in lidar} == {t for t in expected if t >= first_us}
    assert len(lidar) == len({t for t in expected if t >= first_us})
    for r in lidar:
        cloud = LidarPointCloud.from_file(str(root / r["filename"]))
        assert cloud.points.shape[0] == 4 and cloud.points.shape[1] % 32 == 0
        assert not r["is_key_frame"] or r["filename"].startswith("samples/")
    sample = nusc.sample[0]
    assert sample["data"]["LIDAR_TOP"] == keys[0]["token"]
    points, _, _ = nusc.explorer.map_pointcloud_to_image(sample["data"]["LIDAR_TOP"], sample["data"]["CAM_FRONT"])
    assert points.shape[1] > 100


def test_progress_counts_every_camera_frame_radar_sweep_and_lidar_sweep(tmp_path, monkeypatch):
    """The bar's total is the plan's events (lidar sweeps included) and generation advances it to exactly that."""
    import simradar.generate as gen
    from simradar.config import load_sim_config

    bars = []

    class Bar:
        def __init__(self, total, **kwargs):
            self.total, self.n = total, 0
            bars.append(self)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def update(self, n):
            self.n += n

        def set_description(self, text):
            pass

    monkeypatch.setattr(gen, "tqdm", Bar)
    config = load_sim_config(DEFAULT_CONFIG, ["scenes=1", "scene_seconds=1.0", "rig.camera.width_px=320",
                                              "rig.camera.height_px=180", "rig.camera.fx_px=253.2834",
                                              "rig.camera.fy_px=253.2834", "rig.camera.cx_px=163.2534",
                                              "rig.camera.cy_px=98.3014"])
    gen.generate(config, tmp_path / "p", show_progress=False)
    plan = gen.scene_plan(config, 0)
    lidar_sweeps = len(plan.lidar_timestamps_us)
    assert lidar_sweeps > 0
    assert bars[0].total == bars[0].n == len(plan.camera_timestamps_us) + len(plan.radar_timestamps_us) + lidar_sweeps
