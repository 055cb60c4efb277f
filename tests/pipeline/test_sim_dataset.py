"""The pipeline on a simulated export (the shared `sim_dataset` fixture), read only through files."""
import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest
from nuscenes.nuscenes import NuScenes
from nuscenes.utils.data_classes import RadarPointCloud

from star_vlm.config import BenchConfig
from star_vlm.data.loader import iter_keyframes
from star_vlm.data.records import KeyframeRecord
from star_vlm.qa.build import build_bench
from devkit_checks import assert_projection_matches_devkit

VERSION = "v1.0-sim"


@pytest.fixture(scope="module")
def sim_bench(sim_dataset, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sim_bench") / "out"
    cfg = BenchConfig.model_validate({"frames": {"at_scene_start": "repeat"}})
    build_bench(sim_dataset, VERSION, out, cfg, progress=False)
    return out


def test_projection_equals_devkit_on_every_sim_keyframe(sim_dataset):
    with contextlib.redirect_stdout(io.StringIO()):
        nusc = NuScenes(version=VERSION, dataroot=str(sim_dataset), verbose=False)
    cfg = BenchConfig.model_validate({"frames": {"count": 1}})
    records = [r for r in iter_keyframes(nusc, cfg) if isinstance(r, KeyframeRecord)]
    assert len(records) == len(nusc.sample)
    assert_projection_matches_devkit(nusc, records)


def test_sim_radar_labels_match_the_pcd(sim_dataset, sim_bench):
    summary = json.loads((sim_bench / "bench_summary.json").read_text())
    assert summary["skipped"] == 0 and summary["keyframes_used"] > 0
    sample_data = {r["token"]: r for r in json.loads((Path(sim_dataset) / VERSION / "sample_data.json").read_text())}
    recs = [json.loads(line) for line in (sim_bench / "qa_radar.jsonl").read_text().splitlines()]
    assert recs
    for r in recs:
        raw = RadarPointCloud.from_file(str(Path(sim_dataset) / sample_data[r["radar_token"]]["filename"]),
                                        list(range(18)), list(range(8)), list(range(5))).points
        x, y, dyn, vx, vy, amb, inv = raw[[0, 1, 3, 6, 7, 11, 14], r["point_index"]]
        assert inv == 0 and amb == 3 and dyn != 7  # devkit default filters
        assert r["distance_m"] == pytest.approx(np.hypot(x, y), abs=1e-3)
        if r["task"] == "radial_velocity":
            assert r["label_value"] == pytest.approx((x * vx + y * vy) / np.hypot(x, y), abs=0.005 + 1e-9)
        else:
            assert r["label"] == ("moving" if int(dyn) in (0, 2, 6) else "static") and int(dyn) != 4


def test_sim_files_load_with_datasets(sim_bench):
    datasets = pytest.importorskip("datasets")
    for name in ("qa_radar.jsonl", "qa_anno.jsonl", "qa_ego.jsonl"):
        lines = (sim_bench / name).read_text().splitlines()
        ds = datasets.load_dataset("json", data_files=str(sim_bench / name), split="train")
        assert len(ds) == len(lines)
