"""A scene start's keyframe with too few camera frames: the batch loader gives load_keyframe's error without
reloading it, and only once the keyframe camera passed the checks load_keyframe makes first."""
import json

from nuscenes.nuscenes import NuScenes

import tinyroot
from star_vlm.config import BenchConfig
from star_vlm.data import batch_loader
from star_vlm.data.batch_loader import load_batch
from star_vlm.data.loader import SkippedSample, iter_keyframes, ordered_samples


def _devkit(root) -> NuScenes:
    return NuScenes(version=tinyroot.VERSION, dataroot=str(root), verbose=False)


def _reference_skips(nusc: NuScenes, cfg: BenchConfig) -> list[SkippedSample]:
    return [r for r in iter_keyframes(nusc, cfg) if isinstance(r, SkippedSample)]


def test_scene_start_skip_without_reload(tiny_root, monkeypatch):
    cfg = BenchConfig()  # 3 frames at stride 2, at_scene_start=skip
    nusc = _devkit(tiny_root)
    expected = _reference_skips(nusc, cfg)
    assert [s.sample_token for s in expected] == ["sample0"] and "only 1 of 3 camera frames" in expected[0].reason

    def no_reload(*args, **kwargs):
        raise AssertionError("the reference loader was called")

    monkeypatch.setattr(batch_loader, "load_keyframe", no_reload)
    batch, skipped = load_batch(nusc, ordered_samples(nusc), cfg)
    assert skipped == expected and expected[0].file.endswith("sample_data.json")
    assert "sample0" not in batch.sample_tokens and len(batch) == len(ordered_samples(nusc)) - 1


def test_scene_start_with_a_bad_camera_keeps_the_reference_error(tiny_copy):
    table = tiny_copy / tinyroot.VERSION / "calibrated_sensor.json"
    rows = json.loads(table.read_text())
    next(r for r in rows if r["token"] == "cs_cam")["camera_intrinsic"] = [[0.0, 0, 0], [0, 0, 0], [0, 0, 1]]
    table.write_text(json.dumps(rows))
    cfg = BenchConfig()
    nusc = _devkit(tiny_copy)
    expected = _reference_skips(nusc, cfg)
    batch, skipped = load_batch(nusc, ordered_samples(nusc), cfg)
    assert skipped == expected and len(batch) == 0
    assert all("camera_intrinsic" in s.reason for s in skipped)  # sample0 too: the camera is checked first


def test_scene_start_repeat_keeps_the_keyframe(tiny_root):
    cfg = BenchConfig.model_validate({"frames": {"at_scene_start": "repeat"}})
    nusc = _devkit(tiny_root)
    batch, skipped = load_batch(nusc, ordered_samples(nusc), cfg)
    assert skipped == [] and batch.sample_tokens[0] == "sample0"
