"""`SharedLidarSource`: the audit's filters reuse the lidar the pipeline read (answers assembled from the batches
asked before, same arrays as a fresh read), and the pipeline's configured verdict is the registry's."""
from types import SimpleNamespace

import numpy as np

import star_vlm.data.lidar as lidar_module
from star_vlm.audit.collect import collect, filter_inputs
from star_vlm.audit.shared_lidar import SharedLidarSource
from star_vlm.config import load_bench_config
from star_vlm.data.lidar import LidarBatch, LidarSource
from star_vlm.filters import apply_filter


def _fake_batch(*names):
    return SimpleNamespace(sample_tokens=tuple(f"s{n}" for n in names), camera_tokens=tuple(f"c{n}" for n in names))


def _read(self, batch, sweeps=1, move_with_boxes=False):
    """Stand-in for a lidar read: keyframe i of the batch gets i + 1 points whose depth is its sample's number."""
    reads.append(batch.sample_tokens)
    names = [int(t[1:]) for t in batch.sample_tokens]
    keyframe = np.repeat(np.arange(len(names)), np.arange(1, len(names) + 1))
    depth = np.array([names[k] for k in keyframe], dtype=float)
    return LidarBatch(np.zeros((len(depth), 2)), depth, depth + 0.5, keyframe, np.ones(len(names), dtype=bool))


reads: list = []


def test_a_run_made_of_earlier_batches_is_not_read_again(monkeypatch):
    monkeypatch.setattr(LidarSource, "project", _read)
    reads.clear()
    source = SharedLidarSource(nusc=None)
    first, second = source.project(_fake_batch(0, 1)), source.project(_fake_batch(2))
    whole = source.project(_fake_batch(0, 1, 2))
    assert reads == [("s0", "s1"), ("s2",)]  # the run of both batches came from memory
    np.testing.assert_array_equal(whole.depth_m, np.r_[first.depth_m, second.depth_m])
    np.testing.assert_array_equal(whole.keyframe, [0, 1, 1, 2])  # second batch's keyframe 0 is the run's 2
    # not made of whole earlier batches, or another setting: read
    source.project(_fake_batch(1, 2))
    source.project(_fake_batch(0, 1, 2, 3))
    source.project(_fake_batch(0, 1), sweeps=2)
    assert reads[2:] == [("s1", "s2"), ("s0", "s1", "s2", "s3"), ("s0", "s1")]


def test_the_audit_reads_each_lidar_sweep_once_with_a_lidar_filter_configured(sim_dataset, monkeypatch):
    files = []
    original = lidar_module.read_lidar_bin
    monkeypatch.setattr(lidar_module, "read_lidar_bin", lambda path: files.append(str(path)) or original(path))
    cfg = load_bench_config(overrides=["filter.name=lidar_surface"])
    data = collect(sim_dataset, "v1.0-sim", cfg, ("lidar_surface", "lidar_depth", "lidar_neighbours"))
    assert data.filters.lidar_keyframes > 0
    assert len(files) == len(set(files)) == data.filters.lidar_keyframes


def test_the_pipeline_verdict_of_the_configured_filter_is_the_registry_verdict(sim_dataset):
    from star_vlm.data.tables import open_nuscenes
    from star_vlm.pipeline_run import run_pipeline

    cfg = load_bench_config(overrides=["filter.name=lidar_surface"])
    nusc = open_nuscenes(sim_dataset, "v1.0-sim")
    run = run_pipeline(sim_dataset, "v1.0-sim", cfg, nusc=nusc, batch_keyframes=1)
    fresh = apply_filter(cfg.filter, filter_inputs(run, LidarSource(nusc)))
    np.testing.assert_array_equal(run.radar.kept, fresh)
    assert run.radar.kept.any() and not run.radar.kept.all()


def test_a_caller_that_ran_the_pipeline_through_a_shared_source_has_each_sweep_read_once(sim_dataset, monkeypatch):
    from star_vlm.data.tables import open_nuscenes
    from star_vlm.pipeline_run import run_pipeline

    files = []
    original = lidar_module.read_lidar_bin
    monkeypatch.setattr(lidar_module, "read_lidar_bin", lambda path: files.append(str(path)) or original(path))
    cfg = load_bench_config(overrides=["filter.name=lidar_surface"])
    nusc = open_nuscenes(sim_dataset, "v1.0-sim")
    lidar = SharedLidarSource(nusc)  # as the main job would: one source for its pipeline run and its audit
    run = run_pipeline(sim_dataset, "v1.0-sim", cfg, nusc=nusc, lidar=lidar)
    read_by_pipeline = len(files)
    data = collect(sim_dataset, "v1.0-sim", cfg, ("lidar_surface", "lidar_depth", "lidar_neighbours"), run=run,
                   lidar=lidar)
    assert read_by_pipeline == data.filters.lidar_keyframes > 0 and len(files) == read_by_pipeline
