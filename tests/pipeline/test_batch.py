"""The batched pipeline (load_batch + *_batch) equals the per-keyframe one, and its pieces hold closed-form cases."""
import contextlib
import io

import numpy as np
import pytest
import tinyroot
from nuscenes.nuscenes import NuScenes
from pyquaternion import Quaternion
from test_bench import _break_sample

from star_vlm.config import BenchConfig
from star_vlm.data.batch import batch_from_records
from star_vlm.data.batch_loader import annotation_index, iter_batches, load_batch
from star_vlm.data.loader import (
    SkippedSample,
    iter_keyframes,
    load_keyframe,
    ordered_samples,
)
from star_vlm.data.tables import rotation_matrices
from star_vlm.filters import iou_keep_mask, iou_keep_mask_batch, occlusion_keep_mask_batch
from star_vlm.pipeline import (
    anno_queries,
    anno_queries_batch,
    ego_label,
    ego_labels_batch,
    radar_queries,
    radar_queries_batch,
)


def devkit(root, version) -> NuScenes:
    with contextlib.redirect_stdout(io.StringIO()):
        return NuScenes(version=version, dataroot=str(root), verbose=False)


def assert_same(a, b, path=""):
    """Dataclasses field by field: equal ints/bools/strings, floats within 1e-9 (ulp-level reassociation)."""
    for name in a.__dataclass_fields__:
        x, y = getattr(a, name), getattr(b, name)
        where = f"{path}.{name}"
        if hasattr(x, "__dataclass_fields__"):
            assert_same(x, y, where)
        elif isinstance(x, tuple):
            assert x == y, where
        else:
            assert x.shape == y.shape and x.dtype == y.dtype, (where, x.shape, y.shape, x.dtype, y.dtype)
            if x.dtype.kind == "f":
                np.testing.assert_allclose(x, y, rtol=0, atol=1e-9, err_msg=where)
            else:
                np.testing.assert_array_equal(x, y, err_msg=where)


SIM_CONFIGS = [
    {"frames": {"at_scene_start": "repeat"}},
    {"frames": {"count": 1}, "radar": {"sweeps": 3, "filter": "all"}, "filter": {"name": "any"}},
    {"frames": {"count": 1}, "filter": {"name": "off"}, "anno": {"category_prefixes": ["vehicle.car"]}},
]


@pytest.mark.parametrize("overrides", SIM_CONFIGS)
def test_batch_equals_per_keyframe_on_the_sim_export(sim_dataset, overrides):
    cfg = BenchConfig.model_validate(overrides)
    nusc = devkit(sim_dataset, "v1.0-sim")
    pairs = ordered_samples(nusc)
    records = [r for r in iter_keyframes(nusc, cfg) if not isinstance(r, SkippedSample)]
    batch, skipped = load_batch(nusc, pairs, cfg)
    assert not skipped and len(batch) == len(records) == len(pairs)
    assert_same(batch, batch_from_records(records))
    radar, anno, ego = radar_queries_batch(batch, cfg), anno_queries_batch(batch, cfg), ego_labels_batch(batch)
    assert radar.kept.any() and anno.queries.iou_kept.any()
    for b, rec in enumerate(records):
        assert_same(radar.keyframe_queries(b), radar_queries(rec, cfg), "radar")
        assert_same(anno.keyframe_queries(b), anno_queries(rec, cfg), "anno")
        assert ego[b] == pytest.approx(ego_label(rec), abs=1e-12)


def test_annotation_velocities_are_the_devkit_box_velocity(sim_dataset):
    nusc = devkit(sim_dataset, "v1.0-sim")
    index = annotation_index(nusc)
    expected = np.array([nusc.box_velocity(t) for t in index.tokens])
    np.testing.assert_array_equal(index.velocity_global_mps, expected)
    assert np.isfinite(expected).any()


def test_rotation_matrices_match_pyquaternion():
    q = np.random.default_rng(3).normal(size=(50, 4))  # not normalised: both normalise first
    np.testing.assert_allclose(rotation_matrices(q), [Quaternion(x).rotation_matrix for x in q], atol=1e-14)


@pytest.mark.parametrize("how", ["no_camera", "truncated_pcd", "nan_cloud", "missing_image"])
def test_batch_skips_the_same_samples_for_the_same_reasons(tiny_copy, how):
    reason = _break_sample(tiny_copy, how)
    cfg = BenchConfig.model_validate({"frames": {"count": 1}})
    nusc = devkit(tiny_copy, tinyroot.VERSION)
    batch, skipped = load_batch(nusc, ordered_samples(nusc), cfg)
    expected = [r for r in iter_keyframes(nusc, cfg) if isinstance(r, SkippedSample)]
    assert skipped == expected and len(skipped) == 1 and reason in skipped[0].reason
    assert batch.sample_tokens == ("sample0", "sample1")
    kept = [load_keyframe(nusc, sc, s, cfg) for sc, s in ordered_samples(nusc) if s["token"] != "sample2"]
    assert_same(batch, batch_from_records(kept))


def test_occlusion_batch_closed_form_and_no_cross_keyframe_neighbours():
    # Keyframe 0: 10 px apart, 5 m apart in depth -> the far one is occluded; 40 px apart -> kept.
    # Keyframe 1: a near point 4 px from keyframe 0's first point: another image, so it changes nothing; in the
    # same image it would hide both of the first two.
    uv = np.array([[100.0, 100.0], [110.0, 100.0], [300.0, 100.0], [340.0, 100.0], [104.0, 100.0]])
    depth = np.array([10.0, 15.0, 10.0, 15.0, 2.0])
    group = np.array([0, 0, 0, 0, 1])
    assert occlusion_keep_mask_batch(uv, depth, group).tolist() == [True, False, True, True, True]
    assert occlusion_keep_mask_batch(uv, depth, np.zeros(5, int)).tolist() == [False, False, True, True, True]


def test_occlusion_batch_nearest_versus_any():
    # Nearest neighbour of point 1 is point 2 (5 px, farther): "nearest" keeps it; point 0 (20 px, nearer) hides it
    # under "any".
    uv = np.array([[0.0, 0.0], [20.0, 0.0], [25.0, 0.0]]) + 500.0
    depth = np.array([5.0, 10.0, 12.0])
    group = np.zeros(3, int)
    assert occlusion_keep_mask_batch(uv, depth, group, mode="nearest").tolist() == [True, True, False]
    assert occlusion_keep_mask_batch(uv, depth, group, mode="any").tolist() == [True, False, False]


def test_iou_batch_greedy_chain_and_keyframes_apart():
    # A (nearest) overlaps B by IoU 70/130; B overlaps C by 70/130; A and C by 40/160 = 0.25 only. Greedy: A kept,
    # B dropped, C kept because its only overlapping nearer box was dropped. A copy of A in another keyframe is kept.
    a, b, c = [0, 0, 10, 10], [3, 0, 13, 10], [6, 0, 16, 10]
    boxes = np.array([c, a, b, a], dtype=float)
    distance = np.array([30.0, 10.0, 20.0, 50.0])
    group = np.array([0, 0, 0, 1])
    assert iou_keep_mask_batch(boxes, distance, group, 0.3).tolist() == [True, True, False, True]
    assert iou_keep_mask_batch(boxes, distance, np.zeros(4, int), 0.3).tolist() == [True, True, False, False]


def test_iou_batch_compiled_equals_per_keyframe_reference():
    # random crowded keyframes with distance ties and zero-area boxes: the compiled batch gives the numpy
    # reference's verdicts keyframe by keyframe, at thresholds that bite and at a negative one (keeps only the first)
    rng = np.random.default_rng(7)
    m = 600
    x0, y0 = rng.uniform(0, 200, m), rng.uniform(0, 100, m)
    boxes = np.stack([x0, y0, x0 + rng.uniform(0, 60, m), y0 + rng.choice([0.0, 10.0, 40.0], m)], axis=1)
    distance = rng.integers(1, 30, m).astype(float)
    group = np.sort(rng.integers(0, 25, m))
    kept = {}
    for threshold in (0.0, 0.3, 0.7, -1.0):
        kept[threshold] = iou_keep_mask_batch(boxes, distance, group, threshold)
        for g in np.unique(group):
            sel = group == g
            assert kept[threshold][sel].tolist() == iou_keep_mask(boxes[sel], distance[sel], threshold).tolist()
    assert 25 < kept[0.3].sum() < m  # the filter drops some boxes and keeps more than one per keyframe


def test_batch_of_nothing_is_empty(tiny_root):
    nusc = devkit(tiny_root, tinyroot.VERSION)
    cfg = BenchConfig()
    batch, skipped = load_batch(nusc, [], cfg)
    assert len(batch) == 0 and skipped == []
    assert len(radar_queries_batch(batch, cfg).kept) == 0 and len(anno_queries_batch(batch, cfg).keyframe) == 0


def test_iter_batches_chunks_cover_every_keyframe_once(sim_dataset):
    cfg = BenchConfig.model_validate({"frames": {"count": 1}})
    nusc = devkit(sim_dataset, "v1.0-sim")
    pairs = ordered_samples(nusc)
    chunks = list(iter_batches(nusc, pairs, cfg, size=3))
    assert [len(b) for b, _ in chunks] == [min(3, len(pairs) - i) for i in range(0, len(pairs), 3)]
    assert sum((b.sample_tokens for b, _ in chunks), ()) == tuple(s["token"] for _, s in pairs)
    last, _ = chunks[-1]
    rec = load_keyframe(nusc, *pairs[-1], cfg)
    assert_same(radar_queries_batch(last, cfg).keyframe_queries(len(last) - 1), radar_queries(rec, cfg))
    with pytest.raises(ValueError, match="batch size"):
        next(iter_batches(nusc, pairs, cfg, size=0))
