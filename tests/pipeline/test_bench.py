"""`star-vlm bench` end to end on the hand-built dataroot: the record contract, labels recomputed independently
from the pcd and the tables, loading with `datasets`, determinism and bad input."""
import json
import re
from pathlib import Path

import cv2
import numpy as np
import pytest
from nuscenes.utils.data_classes import RadarPointCloud
from pyquaternion import Quaternion

import tinyroot
from star_vlm.cli import main as cli_main
from star_vlm.config import BenchConfig
from star_vlm.errors import StarVLMError
from star_vlm.qa.build import SkippedSampleWarning, build_bench
from star_vlm.qa.frames import frame_rgb, keyframe_rgb
from star_vlm.qa.schema import QARecord

KEYS = {"id", "task", "source", "split", "label", "pixel", "distance_m", "messages", "images", "scene_token",
        "scene_name", "sample_token", "camera_token", "radar_token", "point_index", "instance_token", "focal_scale",
        "intrinsic_px", "frame_timestamps_us", "clean_image", "label_value", "marker"}
PIXEL_RE = re.compile(r"at pixel \((\d+), (\d+)\)")


def read(out: Path, name: str) -> list[dict]:
    return [json.loads(line) for line in (out / name).read_text().splitlines()]


def tables(root: Path) -> dict[str, dict[str, dict]]:
    return {t: {r["token"]: r for r in json.loads((root / tinyroot.VERSION / f"{t}.json").read_text())}
            for t in ("sample_data", "ego_pose", "calibrated_sensor", "sample_annotation")}


def test_record_contract(tiny_bench):
    summary = json.loads((tiny_bench / "bench_summary.json").read_text())
    assert summary["keyframes_used"] == 2 and summary["skipped"] == 1  # first keyframe: no earlier frames (K=3)
    assert "camera frames before the keyframe" in summary["skipped_samples"][0]["reason"]
    scale = 1000.0 / tinyroot.INTRINSIC[0][0]
    w, h = round(tinyroot.IMAGE_W * scale), round(tinyroot.IMAGE_H * scale)
    for name in ("qa_radar.jsonl", "qa_anno.jsonl", "qa_ego.jsonl"):
        recs = read(tiny_bench, name)
        assert recs and len({r["id"] for r in recs}) == len(recs)
        for r in recs:
            assert set(r) == KEYS
            user, assistant = r["messages"]
            assert user["role"] == "user" and assistant["role"] == "assistant"
            assert user["content"].count("<image>") == len(r["images"]) == 3
            assert r["focal_scale"] == pytest.approx(scale)
            assert len(r["frame_timestamps_us"]) == len(r["images"]) and r["frame_timestamps_us"] == sorted(r["frame_timestamps_us"])
            assert r["intrinsic_px"][0] == pytest.approx(1000.0)  # focal unification: fx = f_norm
            assert (tiny_bench / r["clean_image"]).is_file() and r["clean_image"] not in r["images"][:-1] + ([] if r["source"] == "ego" else r["images"][-1:])
            rec = QARecord.from_json(r, tiny_bench / name, 1)
            for img in rec.images:
                assert frame_rgb(rec, img).shape == (h, w, 3)
            if r["source"] == "ego":
                assert r["pixel"] is None and r["task"] == "ego_velocity"
                continue
            x, y = r["pixel"]
            assert 0 <= x < w and 0 <= y < h
            assert [int(v) for v in PIXEL_RE.search(user["content"]).groups()] == [x, y]
            assert r["images"][-1].startswith("images/marked/") and not (tiny_bench / r["images"][-1]).exists()
            marked = keyframe_rgb(QARecord.from_json(r, tiny_bench / name, 1)).astype(int)  # drawn on read
            assert marked[y, x].tolist() == [255, 0, 0]
            assert r["marker"] == {"length_px": 40, "head_px": 14, "thickness_px": 3, "color_rgb": [255, 0, 0]}
            if r["task"] == "motion":
                assert r["label_value"] is None
                assert assistant["content"] == f"The point has motion state {r['label']}."
            else:
                assert isinstance(r["label"], str) and float(r["label"]) == r["label_value"]
                assert assistant["content"] == f"The point has radial velocity {r['label']} m/s relative to the camera."


def test_every_radar_label_matches_the_pcd(tiny_root, tiny_bench):
    t = tables(tiny_root)
    recs = read(tiny_bench, "qa_radar.jsonl")
    for r in recs:
        sd = t["sample_data"][r["radar_token"]]
        raw = RadarPointCloud.from_file(str(tiny_root / sd["filename"]), list(range(18)), list(range(8)),
                                        list(range(5))).points  # every row, in file order
        x, y, dyn, vx, vy = raw[[0, 1, 3, 6, 7], r["point_index"]]
        assert r["distance_m"] == pytest.approx(np.hypot(x, y), abs=1e-3)
        if r["task"] == "radial_velocity":
            assert r["label_value"] == pytest.approx((x * vx + y * vy) / np.hypot(x, y), abs=0.005 + 1e-9)
        else:
            assert r["label"] == {0: "moving", 2: "moving", 6: "moving", 1: "static", 3: "static", 5: "static"}[int(dyn)]
        # Independent projection of this row: radar -> ego -> global -> ego(camera time) -> camera -> pixel.
        cam_sd = t["sample_data"][r["camera_token"]]
        p = np.array([x, y, 0.0])
        for sd_, inverse in ((sd, False), (cam_sd, True)):
            cs, pose = t["calibrated_sensor"][sd_["calibrated_sensor_token"]], t["ego_pose"][sd_["ego_pose_token"]]
            if not inverse:
                p = Quaternion(cs["rotation"]).rotate(p) + cs["translation"]
                p = Quaternion(pose["rotation"]).rotate(p) + pose["translation"]
            else:
                p = Quaternion(pose["rotation"]).inverse.rotate(p - np.array(pose["translation"]))
                p = Quaternion(cs["rotation"]).inverse.rotate(p - np.array(cs["translation"]))
        uv = (np.array(tinyroot.INTRINSIC) @ p)[:2] / p[2]
        s = r["focal_scale"]
        assert r["pixel"] == [int(round((uv[0] + 0.5) * s - 0.5)), int(round((uv[1] + 0.5) * s - 0.5))]
    rows = {(r["point_index"], r["task"]) for r in recs}
    assert (1, "motion") not in rows and (1, "radial_velocity") not in rows  # occluded by row 0 (5 px, 0.5 m)
    assert not any(i in (4, 5) for i, _ in rows)  # invalid_state 1 and dyn_prop 7: devkit default filters
    assert (3, "radial_velocity") in rows and (3, "motion") not in rows  # dyn_prop 4: no motion question


def test_anno_and_ego_labels_match_the_scene(tiny_root, tiny_bench):
    t = tables(tiny_root)
    heading = np.array([np.cos(tinyroot.EGO_HEADING_RAD), np.sin(tinyroot.EGO_HEADING_RAD), 0.0])
    v_cam = tinyroot.EGO_SPEED_MPS * heading  # straight constant-speed drive: camera velocity = ego velocity
    recs = read(tiny_bench, "qa_anno.jsonl")
    assert {(r["instance_token"], r["task"]) for r in recs} >= {("inst_moving", "motion"), ("inst_parked", "motion")}
    for r in recs:
        ann = next(a for a in t["sample_annotation"].values()
                   if a["sample_token"] == r["sample_token"] and a["instance_token"] == r["instance_token"])
        cam_sd = t["sample_data"][r["camera_token"]]
        pose = t["ego_pose"][cam_sd["ego_pose_token"]]
        cam_pos = np.array(pose["translation"]) + Quaternion(pose["rotation"]).rotate(tinyroot.CAMERA_T)
        query = np.array(ann["translation"]) - [0.0, 0.0, ann["size"][2] / 2 - 0.3]
        ray = (query - cam_pos) / np.linalg.norm(query - cam_pos)
        v_box = (12.0 if r["instance_token"] == "inst_moving" else 0.0) * heading
        assert r["distance_m"] == pytest.approx(np.linalg.norm(query - cam_pos), abs=1e-3)
        if r["task"] == "radial_velocity":
            assert r["label_value"] == pytest.approx(np.dot(v_box - v_cam, ray), abs=0.005 + 1e-6)
        else:
            assert r["label"] == ("moving" if r["instance_token"] == "inst_moving" else "static")
    ego = read(tiny_bench, "qa_ego.jsonl")
    assert [r["label_value"] for r in ego] == [tinyroot.EGO_SPEED_MPS] * 2
    assert [r["label"] for r in ego] == [f"{tinyroot.EGO_SPEED_MPS:.2f}"] * 2


def test_datasets_loads_the_files_as_written(tiny_bench):
    datasets = pytest.importorskip("datasets")
    for name in ("qa_radar.jsonl", "qa_anno.jsonl", "qa_ego.jsonl"):
        ds = datasets.load_dataset("json", data_files=str(tiny_bench / name), split="train")
        written = read(tiny_bench, name)
        assert len(ds) == len(written)
        assert [row["id"] for row in ds] == [r["id"] for r in written]
        assert ds[0]["messages"] == written[0]["messages"] and ds[0]["label"] == written[0]["label"]


def test_same_input_same_bytes(tiny_root, tiny_bench, tmp_path):
    out = tmp_path / "again"
    build_bench(tiny_root, tinyroot.VERSION, out, progress=False)
    for path in sorted(tiny_bench.rglob("*")):
        if path.is_file():
            assert (out / path.relative_to(tiny_bench)).read_bytes() == path.read_bytes(), path


def test_pixel_reference_coords_draws_no_arrow(tiny_root, tmp_path):
    cfg = BenchConfig.model_validate({"prompt": {"pixel_reference": "coords"}, "frames": {"count": 1}})
    build_bench(tiny_root, tinyroot.VERSION, tmp_path / "o", cfg, progress=False)
    recs = read(tmp_path / "o", "qa_radar.jsonl")
    assert all(r["images"][-1].startswith("images/frames/") for r in recs)
    assert "red arrow" not in recs[0]["messages"][0]["content"]
    assert not (tmp_path / "o" / "images" / "marked").exists()


def test_bad_input_dataroot_without_version(tiny_copy, tmp_path):
    with pytest.raises(StarVLMError, match="version folder 'v1.0-nope' not found"):
        build_bench(tiny_copy, "v1.0-nope", tmp_path / "o")
    assert not (tmp_path / "o").exists()


def test_bad_input_missing_table_via_cli(tiny_copy, tmp_path, capsys):
    (tiny_copy / tinyroot.VERSION / "ego_pose.json").unlink()
    rc = cli_main(["bench", str(tiny_copy), "--version", tinyroot.VERSION, "--out", str(tmp_path / "o")])
    assert rc == 2
    assert "ego_pose.json: nuScenes table 'ego_pose' is missing" in capsys.readouterr().err


def _break_sample(root: Path, how: str) -> str:
    """Break sample2 (the last keyframe) in one way; return the text its skip reason must contain."""
    sd_path = root / tinyroot.VERSION / "sample_data.json"
    sds = {r["token"]: r for r in json.loads(sd_path.read_text())}
    if how == "no_camera":
        tables_path = root / tinyroot.VERSION / "sample.json"
        data = json.loads(tables_path.read_text())
        # The devkit builds sample['data'] from sample_data: move the keyframe camera to a sweep.
        sds["cam_front_12"]["is_key_frame"] = False
        sd_path.write_text(json.dumps(list(sds.values())))
        tables_path.write_text(json.dumps(data))
        return "has no 'CAM_FRONT'"
    if how == "no_radar":
        sds["radar_front_12"]["is_key_frame"] = False
        sd_path.write_text(json.dumps(list(sds.values())))
        return "has no 'RADAR_FRONT'"
    if how == "truncated_pcd":
        path = root / sds["radar_front_12"]["filename"]
        path.write_bytes(path.read_bytes()[:-50])
        return f"{path.name}: truncated pcd"
    if how == "nan_cloud":
        rows = tinyroot.RADAR_POINTS.copy()
        rows[1, 0] = np.nan
        (root / sds["radar_front_12"]["filename"]).write_bytes(tinyroot.pcd_bytes(rows))
        return "field 'x' is not finite in pcd row 1"
    if how == "missing_image":
        path = root / sds["cam_front_12"]["filename"]
        path.unlink()
        return f"{path.name}: camera image not found"
    raise ValueError(how)


@pytest.mark.parametrize("how", ["no_camera", "no_radar", "truncated_pcd", "nan_cloud", "missing_image"])
def test_one_bad_sample_is_skipped_with_a_warning_and_counted(tiny_copy, tmp_path, how):
    reason = _break_sample(tiny_copy, how)
    cfg = BenchConfig.model_validate({"frames": {"count": 1}})
    with pytest.warns(SkippedSampleWarning, match=re.escape(reason)):
        summary = build_bench(tiny_copy, tinyroot.VERSION, tmp_path / "o", cfg, progress=False)
    assert summary["keyframes_used"] == 2 and summary["skipped"] == 1
    assert summary["skipped_samples"][0]["sample_token"] == "sample2"
    assert reason in summary["skipped_samples"][0]["reason"]
    assert not any(r["sample_token"] == "sample2" for r in read(tmp_path / "o", "qa_radar.jsonl"))


def test_all_samples_bad_is_an_error_naming_the_file(tiny_copy, tmp_path):
    for path in (tiny_copy / "samples" / "CAM_FRONT").glob("*.jpg"):
        path.unlink()
    with pytest.raises(StarVLMError, match=r"no usable sample \(3 skipped; first: .*\.jpg: camera image not found"):
        with pytest.warns(SkippedSampleWarning):
            build_bench(tiny_copy, tinyroot.VERSION, tmp_path / "o", BenchConfig(), progress=False)
    assert not (tmp_path / "o" / "qa_radar.jsonl").exists()


def test_non_empty_out_needs_overwrite(tiny_root, tiny_bench):
    with pytest.raises(StarVLMError, match="not empty"):
        build_bench(tiny_root, tinyroot.VERSION, tiny_bench)
