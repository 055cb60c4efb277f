"""An urban export (configs/sim/urban.yaml, one 20 s scene) carries all three vehicle attributes, and `star-vlm tad`
finds the ego Stopped, Starting and Stopping in it (the ego waits at a red light and drives on)."""
import json
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
import pytest
import yaml

from simradar.cli import main as simradar_main
from star_vlm.cli import main as star_vlm_main

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.fixture(scope="module")
def urban_export(tmp_path_factory) -> Path:
    """One urban scene; only keyframes and the two frames before each are rendered (TAD reads no others)."""
    tmp = tmp_path_factory.mktemp("urban")
    raw = yaml.safe_load((CONFIGS / "sim" / "urban.yaml").read_text())
    raw["rig_file"] = str((CONFIGS / "rig" / "nuscenes.yaml").resolve())
    raw["export"] = {**raw.get("export", {}), "camera_frames": "keyframes_and_previous", "frames_before_keyframe": 2}
    config = tmp / "urban.yaml"
    config.write_text(yaml.safe_dump(raw))
    root = tmp / "dataroot"
    assert simradar_main(["generate", "--config", str(config), "--out", str(root), "--scenes", "1", "--seconds", "20",
                          "--no-progress"]) == 0
    return root


def _table(root: Path, name: str) -> list[dict]:
    return json.loads((root / "v1.0-sim" / f"{name}.json").read_text())


def test_all_three_vehicle_attributes_and_parked_ones_never_move(urban_export):
    names = {a["token"]: a["name"] for a in _table(urban_export, "attribute")}
    annotations = _table(urban_export, "sample_annotation")
    attrs = Counter(names[t] for a in annotations for t in a["attribute_tokens"])
    shares = {k: v / sum(attrs.values()) for k, v in attrs.items()}
    assert {"vehicle.moving", "vehicle.parked", "vehicle.stopped"} <= set(shares), shares
    assert min(shares[k] for k in ("vehicle.moving", "vehicle.parked", "vehicle.stopped")) > 0.05, shares
    by_instance = defaultdict(list)
    for a in annotations:
        by_instance[a["instance_token"]].append(a)
    for rows in by_instance.values():
        kinds = {names[t] for r in rows for t in r["attribute_tokens"]}
        if "vehicle.parked" in kinds:  # parked is for a whole life: the box never moves, nor turns moving
            assert kinds == {"vehicle.parked"}
            xyz = np.array([r["translation"] for r in rows])
            assert np.ptp(xyz, axis=0).max() == 0.0


def test_tad_finds_stopped_starting_and_stopping(urban_export, tmp_path):
    out = tmp_path / "tad"
    assert star_vlm_main(["tad", str(urban_export), "--version", "v1.0-sim", "--out", str(out), "--window-s", "2.0",
                          "--frames", "3", "--seed", "1"]) == 0
    counts = json.loads((out / "tad_summary.json").read_text())["phrase_counts"]
    assert all(counts[p] > 0 for p in ("Stopped", "Starting", "Stopping")), counts
    # A 'Stopped' window is one in which the ego's pose does not move (speed < 0.3 m/s for 2 s: < 0.6 m).
    pose_at = {p["timestamp"]: np.array(p["translation"]) for p in _table(urban_export, "ego_pose")}
    rows = [json.loads(line) for line in (out / "tad_vqa.jsonl").read_text().splitlines()]
    stopped = [r for r in rows if r["answer"] == "Stopped"]
    assert stopped
    for row in stopped:
        xyz = np.array([pose_at[t] for t in row["frame_timestamps_us"]])
        assert np.linalg.norm(xyz - xyz[-1], axis=1).max() < 0.6
