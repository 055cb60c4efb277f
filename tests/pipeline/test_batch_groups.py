"""Batches of many scenes: whole scenes per batch, the same numbers for any batch size, the annotation index's
per-sample order equal to the devkit's sample["anns"] sorted by token."""
import dataclasses

import numpy as np
import pytest
import tinyroot

from star_vlm.config import BenchConfig
from star_vlm.data.batch_loader import annotation_index
from star_vlm.data.loader import load_keyframe, ordered_samples
from star_vlm.data.tables import open_nuscenes
from star_vlm.pipeline_run import batch_groups, run_pipeline, scene_groups
from test_one_pipeline import three_scenes  # noqa: F401 (fixture)

K1 = BenchConfig.model_validate({"frames": {"count": 1}})


def _plain(x):
    """Every array as (dtype, shape, bytes), so that equality is bitwise (NaN included)."""
    if dataclasses.is_dataclass(x):
        return {f.name: _plain(getattr(x, f.name)) for f in dataclasses.fields(x) if f.name != "cfg"}
    if isinstance(x, (tuple, list)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.dtype.str, x.shape, x.tobytes()
    return x


def test_batch_groups_join_whole_scenes(three_scenes):  # noqa: F811
    pairs = ordered_samples(open_nuscenes(three_scenes, tinyroot.VERSION))
    scenes = scene_groups(pairs)
    assert [len(g) for g in scenes] == [3, 3, 3]
    assert batch_groups(pairs, 1) == scenes
    assert [len(g) for g in batch_groups(pairs, 4)] == [6, 3]  # a scene is never split
    assert batch_groups(pairs, 100) == [pairs]
    with pytest.raises(ValueError):
        batch_groups(pairs, 0)


def test_run_pipeline_is_bitwise_the_same_for_any_batch_size(three_scenes):  # noqa: F811
    nusc = open_nuscenes(three_scenes, tinyroot.VERSION)
    runs = [run_pipeline(three_scenes, tinyroot.VERSION, K1, nusc=nusc, batch_keyframes=n) for n in (1, 4, 9)]
    metas = [_plain(list(run.keyframes)) for run in runs]  # each keyframe's KeyframeMeta, as the QA writer reads it
    assert len(metas[0]) == 9
    assert metas[0] == metas[1] == metas[2]
    assert _plain(runs[0]) == _plain(runs[1]) == _plain(runs[2])


def test_annotation_index_sample_order_is_the_sorted_devkit_anns(sim_dataset):
    nusc = open_nuscenes(sim_dataset, "v1.0-sim")
    index = annotation_index(nusc)
    assert len(index.by_sample) == len(nusc.sample_annotation) > 0
    for sample in nusc.sample:
        s = index.sample_row[sample["token"]]
        rows = index.by_sample[index.sample_start[s]:index.sample_start[s + 1]]
        assert [index.tokens[r] for r in rows] == sorted(sample["anns"])
        assert [index.instance_tokens[r] for r in rows] == [nusc.get("sample_annotation", t)["instance_token"]
                                                            for t in sorted(sample["anns"])]


def test_keyframe_metas_read_as_the_reference_loader_builds_them(sim_dataset):
    # each KeyframeMeta, built when read from the run's columns, against load_keyframe's record of the same sample
    cfg = BenchConfig()
    nusc = open_nuscenes(sim_dataset, "v1.0-sim")
    run = run_pipeline(sim_dataset, "v1.0-sim", cfg, nusc=nusc, batch_keyframes=1)
    pairs = {s["token"]: (scene, s) for scene, s in ordered_samples(nusc)}
    assert len(run) >= 3 and len(list(run.keyframes)) == len(run)
    for meta in run.keyframes:
        rec = load_keyframe(nusc, *pairs[meta.sample_token], cfg)
        assert (meta.scene_token, meta.scene_name) == (rec.scene_token, rec.scene_name)
        assert meta.sweep_tokens == tuple(s.token for s in rec.sweeps)
        assert meta.sweep_paths == tuple(s.path for s in rec.sweeps)
        assert meta.instance_tokens == rec.annotations.instance_tokens
        assert meta.camera is meta.frames[-1] and len(meta.frames) == len(rec.frames) == cfg.frames.count
        for mine, ref in zip(meta.frames, rec.frames):
            assert (mine.token, mine.path, mine.timestamp_us, mine.width_px, mine.height_px) == \
                (ref.token, ref.path, ref.timestamp_us, ref.width_px, ref.height_px)
            for name in ("intrinsic", "ego_from_camera", "global_from_ego"):
                np.testing.assert_allclose(getattr(mine, name), getattr(ref, name), rtol=0, atol=1e-9)
    assert run.keyframes[-1].sample_token == run.batch.sample_tokens[-1]
    with pytest.raises(IndexError):
        run.keyframes[len(run)]
