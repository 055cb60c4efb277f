"""The one pipeline at scale: PipelineRun by scene, sharded benches (processes, Ray) byte-identical, markers drawn on
read or materialized, one type per QA column, and the bad input found by a new user (each with its siblings)."""
import json
import shutil
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from pyquaternion import Quaternion

import tinyroot
from star_vlm.cli import main as cli_main
from star_vlm.config import BenchConfig
from star_vlm.data.tables import open_nuscenes
from star_vlm.errors import StarVLMError
from star_vlm.pipeline_run import run_pipeline, scene_groups
from star_vlm.data.loader import ordered_samples
from star_vlm.qa.build import SkippedSampleWarning, build_bench
from star_vlm.qa.frames import keyframe_rgb
from star_vlm.qa.schema import QARecord

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from scale_tables import replicate_scenes  # noqa: E402

K1 = BenchConfig.model_validate({"frames": {"count": 1}})


@pytest.fixture(scope="module")
def three_scenes(tiny_root, tmp_path_factory) -> Path:
    return replicate_scenes(tiny_root, tinyroot.VERSION, tmp_path_factory.mktemp("three") / "root", 3)


def files_of(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}


def read(out: Path, name: str) -> list[dict]:
    return [json.loads(line) for line in (out / name).read_text().splitlines()]


def test_run_pipeline_is_the_concatenation_of_its_scenes(three_scenes):
    nusc = open_nuscenes(three_scenes, tinyroot.VERSION)
    whole = run_pipeline(three_scenes, tinyroot.VERSION, K1, nusc=nusc)
    groups = scene_groups(ordered_samples(nusc))
    assert len(groups) == 3 and len(whole) == 9
    b = 0
    for group in groups:
        part = run_pipeline(three_scenes, tinyroot.VERSION, K1, nusc=nusc, pairs=group)
        for i in range(len(part)):
            x, y = whole.radar.keyframe_queries(b), part.radar.keyframe_queries(i)
            np.testing.assert_array_equal(x.projected.uv_px, y.projected.uv_px)
            np.testing.assert_array_equal(x.kept, y.kept)
            np.testing.assert_array_equal(whole.anno.keyframe_queries(b).radial_velocity_mps,
                                          part.anno.keyframe_queries(i).radial_velocity_mps)
            m, n = whole.keyframes[b], part.keyframes[i]
            assert (m.sample_token, m.sweep_tokens, m.instance_tokens) == (n.sample_token, n.sweep_tokens,
                                                                           n.instance_tokens)
            assert whole.ego_speed_mps[b] == part.ego_speed_mps[i]
            b += 1
    # the copies are the same scene under other tokens: same numbers, and the ego speed of the hand-built drive
    np.testing.assert_allclose(whole.ego_speed_mps, tinyroot.EGO_SPEED_MPS, rtol=1e-9)
    assert whole.provenance()["config"] == K1.model_dump(mode="json")


def test_bench_is_the_same_bytes_for_any_workers_and_on_ray(three_scenes, tmp_path):
    build_bench(three_scenes, tinyroot.VERSION, tmp_path / "w1", K1, progress=False, workers=1)
    build_bench(three_scenes, tinyroot.VERSION, tmp_path / "w2", K1, progress=False, workers=2)
    one, two = files_of(tmp_path / "w1"), files_of(tmp_path / "w2")
    assert one == two and len(read(tmp_path / "w1", "qa_radar.jsonl")) > 0
    assert json.loads(one["bench_summary.json"])["keyframes_used"] == 9
    try:
        import ray
    except ImportError:
        pytest.skip("ray is not installed (pip install 'simradar-star-vlm[ray]'); process pools were checked")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        build_bench(three_scenes, tinyroot.VERSION, tmp_path / "ray", K1, progress=False, ray_address="auto")
    finally:
        ray.shutdown()
    assert files_of(tmp_path / "ray") == one


def test_materialized_marked_files_match_the_arrow_drawn_on_read(tiny_root, tmp_path):
    build_bench(tiny_root, tinyroot.VERSION, tmp_path / "lazy", K1, progress=False)
    build_bench(tiny_root, tinyroot.VERSION, tmp_path / "files", K1, progress=False, materialize=True)
    for name in ("qa_radar.jsonl", "qa_anno.jsonl", "qa_ego.jsonl"):  # the records do not change
        assert (tmp_path / "lazy" / name).read_bytes() == (tmp_path / "files" / name).read_bytes()
    assert not (tmp_path / "lazy" / "images" / "marked").exists()
    path = tmp_path / "files" / "qa_radar.jsonl"
    for n, row in enumerate(read(tmp_path / "files", "qa_radar.jsonl"), 1):
        rec = QARecord.from_json(row, path, n)
        assert Path(rec.images[-1]).is_file()
        on_disk = keyframe_rgb(rec).astype(int)
        drawn = keyframe_rgb(QARecord.from_json(row, tmp_path / "lazy" / "qa_radar.jsonl", n)).astype(int)
        x, y = rec.pixel
        assert drawn[y, x].tolist() == [255, 0, 0]
        assert on_disk[y, x, 0] > 180 and on_disk[y, x, 1] < 90  # the JPEG keeps the red tip (4:4:4)
        assert np.abs(on_disk - drawn).mean() < 3.0  # JPEG noise only
        red = (drawn[..., 0] == 255) & (drawn[..., 1] == 0)
        clean = cv2.imread(rec.clean_image)[..., ::-1]
        assert 40 < red.sum() and not ((clean[..., 0] == 255) & (clean[..., 1] == 0)).any()


def test_label_columns_have_one_type_each(tiny_bench):
    datasets = pytest.importorskip("datasets")
    ds = datasets.load_dataset("json", data_files=str(tiny_bench / "qa_radar.jsonl"), split="train")
    assert ds.features["label"].dtype == "string" and ds.features["label_value"].dtype == "float64"
    written = read(tiny_bench, "qa_radar.jsonl")
    for row, rec in zip(ds, written):
        assert row["label"] == rec["label"] and row["label_value"] == rec["label_value"]
        if rec["task"] == "radial_velocity":
            assert row["label"] == f"{row['label_value']:.2f}"
        else:
            assert row["label_value"] is None and row["label"] in ("moving", "static")


def test_reader_takes_old_numeric_labels_and_refuses_a_mismatch(tiny_bench):
    path = tiny_bench / "qa_radar.jsonl"
    row = next(r for r in read(tiny_bench, "qa_radar.jsonl") if r["task"] == "radial_velocity")
    old = {k: v for k, v in row.items() if k not in ("label_value", "marker")} | {"label": row["label_value"]}
    assert QARecord.from_json(old, path, 1).label == row["label_value"]
    with pytest.raises(StarVLMError, match=r"qa_radar.jsonl:7: field 'label' is '9.99' but 'label_value'"):
        QARecord.from_json(row | {"label": "9.99"}, path, 7)
    with pytest.raises(StarVLMError, match="field 'marker' must be null or an object"):
        QARecord.from_json(row | {"marker": [1, 2]}, path, 7)


@pytest.mark.parametrize("text, message", [
    ("- radar\n- occlusion\n", "expected a mapping (key: value) at the top level, got a YAML list"),
    ("", "config file is empty (write '{}' to take every default)"),
    ("just a word\n", "got a YAML string"),
    ("radar: [unclosed\n", "not valid YAML"),
])
def test_bad_config_file_is_one_line_naming_the_file(tiny_root, tmp_path, capsys, text, message):
    config = tmp_path / "bench.yaml"
    config.write_text(text)
    rc = cli_main(["bench", str(tiny_root), "--version", tinyroot.VERSION, "--out", str(tmp_path / "o"),
                   "--config", str(config), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and str(config) in err[0] and message in err[0]
    assert not (tmp_path / "o").exists()


def test_bench_prints_the_first_skipped_samples_then_one_line(capsys):
    from star_vlm.commands.bench import SKIPS_PRINTED, WarningPrinter

    show = WarningPrinter()
    for k in range(SKIPS_PRINTED + 5):
        show(f"sample s{k} skipped: f{k}.pcd: truncated", SkippedSampleWarning, "x.py", 1)
    show("something else", UserWarning, "x.py", 1)
    err = capsys.readouterr().err.strip().splitlines()
    assert [f"sample s{k} skipped" in line for k, line in enumerate(err[:SKIPS_PRINTED])] == [True] * SKIPS_PRINTED
    assert "more samples skipped" in err[SKIPS_PRINTED] and "bench_summary.json" in err[SKIPS_PRINTED]
    assert err[SKIPS_PRINTED + 1:] == ["star-vlm bench: warning: something else"]  # other warnings still print


@pytest.mark.parametrize("how", ["corrupt_image", "truncated_pcd", "missing_image"])
def test_skipped_sample_names_its_file_in_warning_summary_and_last_line(tiny_copy, tmp_path, capsys, how):
    tables = {r["token"]: r for r in json.loads((tiny_copy / tinyroot.VERSION / "sample_data.json").read_text())}
    target = tiny_copy / tables["radar_front_12" if how == "truncated_pcd" else "cam_front_12"]["filename"]
    if how == "corrupt_image":
        target.write_bytes(b"\xff\xd8 not a jpeg")
    elif how == "truncated_pcd":
        target.write_bytes(target.read_bytes()[:-50])
    else:
        target.unlink()
    out = tmp_path / "o"
    rc = cli_main(["bench", str(tiny_copy), "--version", tinyroot.VERSION, "--out", str(out), "--no-progress",
                   "--set", "frames.count=1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 0 and all(line.startswith("star-vlm bench: ") for line in err)  # no Python warning blocks
    assert str(target) in err[0] and "sample sample2 skipped" in err[0]
    assert str(target) in err[-1] and "2 keyframes" in err[-1] and "1 samples skipped" in err[-1]
    summary = json.loads((out / "bench_summary.json").read_text())
    assert summary["skipped_samples"][0]["file"] == str(target)
    assert str(target) in summary["skipped_samples"][0]["reason"]


def test_warning_of_the_api_is_one_line_naming_the_file(tiny_copy, tmp_path):
    target = tiny_copy / "samples" / "CAM_FRONT"
    image = sorted(target.glob("*.jpg"))[-1]
    image.write_bytes(b"garbage")
    with pytest.warns(SkippedSampleWarning) as caught:
        build_bench(tiny_copy, tinyroot.VERSION, tmp_path / "o", K1, progress=False)
    (message,) = [str(w.message) for w in caught]
    assert "\n" not in message and str(image) in message and "not decodable" in message


@pytest.mark.parametrize("table, text, message", [
    ("sample_annotation", "[{\"token\": ", "table 'sample_annotation' is not valid JSON"),
    ("ego_pose", "{\"token\": \"x\"}", "table 'ego_pose' must be a JSON list of records, got a dict"),
    ("instance", "[1, 2]", "table 'instance' record 0 is not an object with a 'token'"),
])
def test_a_malformed_table_is_named(tiny_copy, table, text, message):
    path = tiny_copy / tinyroot.VERSION / f"{table}.json"
    path.write_text(text)
    with pytest.raises(StarVLMError) as err:
        open_nuscenes(tiny_copy, tinyroot.VERSION)
    assert str(err.value).startswith(str(path)) and message in str(err.value)


def _cut_links(root: Path, tokens: set[str]) -> None:
    """Make the given sample_data records have no prev / next (and nothing point at them)."""
    path = root / tinyroot.VERSION / "sample_data.json"
    rows = json.loads(path.read_text())
    for r in rows:
        if r["token"] in tokens:
            r["prev"] = r["next"] = ""
        if r["prev"] in tokens:
            r["prev"] = ""
        if r["next"] in tokens:
            r["next"] = ""
    path.write_text(json.dumps(rows))


def test_keyframe_camera_without_neighbours_takes_the_ego_poses_of_another_channel(tiny_copy, tmp_path):
    _cut_links(tiny_copy, {"cam_front_12"})  # sample2's CAM_FRONT: no prev, no next (as on some real samples)
    summary = build_bench(tiny_copy, tinyroot.VERSION, tmp_path / "o", K1, progress=False)
    assert summary["skipped"] == 0 and summary["keyframes_used"] == 3
    ego = {r["sample_token"]: r["label_value"] for r in read(tmp_path / "o", "qa_ego.jsonl")}
    assert ego["sample2"] == tinyroot.EGO_SPEED_MPS  # RADAR_FRONT poses 11 -> 12: the constant 8 m/s drive
    radar = [r for r in read(tmp_path / "o", "qa_radar.jsonl") if r["sample_token"] == "sample2"]
    anno = [r for r in read(tmp_path / "o", "qa_anno.jsonl") if r["sample_token"] == "sample2"]
    assert radar and {r["task"] for r in anno} == {"motion", "radial_velocity"}
    heading = np.array([np.cos(tinyroot.EGO_HEADING_RAD), np.sin(tinyroot.EGO_HEADING_RAD), 0.0])
    tables = {r["token"]: r for r in json.loads((tiny_copy / tinyroot.VERSION / "ego_pose.json").read_text())}
    pose = tables["pose_cam_front_12"]
    cam_pos = np.array(pose["translation"]) + Quaternion(pose["rotation"]).rotate(tinyroot.CAMERA_T)
    box = np.array(tinyroot.box_center("parked", 1.0)) - [0.0, 0.0, 1.5 / 2 - 0.3]
    ray = (box - cam_pos) / np.linalg.norm(box - cam_pos)
    parked = next(r for r in anno if r["instance_token"] == "inst_parked" and r["task"] == "radial_velocity")
    assert parked["label_value"] == pytest.approx(np.dot(-tinyroot.EGO_SPEED_MPS * heading, ray), abs=0.005 + 1e-6)


def test_sample_without_any_pose_pair_keeps_radar_and_motion_records(tiny_copy, tmp_path):
    _cut_links(tiny_copy, {"cam_front_12", "radar_front_12"})
    summary = build_bench(tiny_copy, tinyroot.VERSION, tmp_path / "o", K1, progress=False)
    assert summary["skipped"] == 0 and summary["counts"]["ego_velocity_unknown"] == 1
    assert "sample2" not in {r["sample_token"] for r in read(tmp_path / "o", "qa_ego.jsonl")}
    assert any(r["sample_token"] == "sample2" for r in read(tmp_path / "o", "qa_radar.jsonl"))
    anno = {r["task"] for r in read(tmp_path / "o", "qa_anno.jsonl") if r["sample_token"] == "sample2"}
    assert anno == {"motion"}  # the anno radial velocity needs the camera velocity


def test_tad_refuses_a_non_empty_out_without_overwrite(tmp_path, capsys):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "keep.txt").write_text("mine")
    rc = cli_main(["tad", str(tmp_path / "no_root"), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "not empty (pass --overwrite" in err[0]
    assert (tmp_path / "out" / "keep.txt").read_text() == "mine"
    shutil.rmtree(tmp_path / "out")
