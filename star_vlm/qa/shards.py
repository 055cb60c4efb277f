"""Bench shards: one scene through the pipeline into QA lines and images, run in this process, a local process pool
or on a Ray cluster. Each shard returns its lines; `star_vlm.qa.build` merges them in scene order.

A shard's output depends only on its scene (one pipeline batch per scene, images named by camera token), so how the
shards are spread over workers never changes a byte of the bench.
"""
from __future__ import annotations

import multiprocessing
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from nuscenes.nuscenes import NuScenes

from star_vlm.config import BenchConfig
from star_vlm.data.batch_loader import AnnotationIndex, Files, annotation_index
from star_vlm.data.loader import SampleError, SkippedSample
from star_vlm.data.tables import open_nuscenes
from star_vlm.errors import StarVLMError
from star_vlm.pipeline_run import PipelineRun, run_pipeline
from star_vlm.qa.images import ImageStore
from star_vlm.qa.records import KeyframeQA


@dataclass(frozen=True)
class ShardTask:
    """One scene of the bench (picklable: it travels to worker processes and Ray nodes)."""

    dataroot: str
    version: str
    cfg: BenchConfig
    out: str
    sample_tokens: tuple[str, ...]  # the scene's samples, in order
    split: str
    materialize: bool


@dataclass
class ShardResult:
    lines: dict[str, str] = field(default_factory=dict)  # source -> JSONL text
    record_counts: Counter = field(default_factory=Counter)  # source/task/split
    counts: Counter = field(default_factory=Counter)  # filter and label counts
    skipped: list[SkippedSample] = field(default_factory=list)
    used: int = 0


def write_run(run: PipelineRun, splits: dict[str, str], out: str | Path, materialize: bool,
              order: dict[str, int] | None = None) -> ShardResult:
    """QA lines of every keyframe of `run` (images written under OUT/images); a keyframe whose image cannot be read
    is skipped like a sample the loader rejected. `order`: sample token -> position, to sort the skipped samples."""
    out = Path(out)
    images = ImageStore(out, run.cfg, materialize)
    cfg, result = run.cfg, ShardResult()
    parts: dict[str, list[str]] = {}
    skipped = list(run.skipped)
    for b, meta in enumerate(run.keyframes):
        try:
            qa = KeyframeQA(meta, splits[meta.scene_name], cfg, images)
            counts: Counter = Counter()
            records = []
            if "radar" in cfg.prompt.sources:
                records += qa.radar(run.radar.keyframe_queries(b), counts)
            if "anno" in cfg.prompt.sources:
                records += qa.anno(run.anno.keyframe_queries(b), counts)
            records += qa.ego(float(run.ego_speed_mps[b]), counts)
        except SampleError as exc:
            skipped.append(SkippedSample.of(meta.sample_token, exc))
            continue
        for rec in records:
            parts.setdefault(rec.source, []).append(rec.to_json(out))
            result.record_counts[f"{rec.source}/{rec.task}/{rec.split}"] += 1
        result.counts.update(counts)
        result.counts[f"ego_velocity_source/{run.batch.ego_velocity_source[b]}"] += 1
        result.used += 1
    result.lines = {source: "".join(line + "\n" for line in lines) for source, lines in parts.items()}
    if order is not None:
        skipped.sort(key=lambda s: order[s.sample_token])
    result.skipped = skipped
    return result


@dataclass
class Dataset:
    """Per-dataroot state a process opens once and every shard it runs shares."""

    nusc: NuScenes
    index: AnnotationIndex
    files: Files
    samples: dict[str, dict]  # token -> sample
    scenes: dict[str, dict]  # token -> scene

    @staticmethod
    def of(nusc: NuScenes) -> "Dataset":
        return Dataset(nusc, annotation_index(nusc), Files(nusc.dataroot), {s["token"]: s for s in nusc.sample},
                       {s["token"]: s for s in nusc.scene})


def bench_shard(task: ShardTask, data: Dataset) -> ShardResult:
    """One scene: pipeline, QA lines, images."""
    pairs = [(data.scenes[data.samples[t]["scene_token"]], data.samples[t]) for t in task.sample_tokens]
    run = run_pipeline(task.dataroot, task.version, task.cfg, nusc=data.nusc, pairs=pairs, index=data.index,
                       files=data.files)
    order = {t: i for i, t in enumerate(task.sample_tokens)}
    return write_run(run, {pairs[0][0]["name"]: task.split}, task.out, task.materialize, order)


_DATASETS: dict[tuple[str, str], Dataset] = {}  # per process: forked in from the parent, or opened once


def _dataset(dataroot: str, version: str) -> Dataset:
    key = (dataroot, version)
    if key not in _DATASETS:
        _DATASETS[key] = Dataset.of(open_nuscenes(dataroot, version))
    return _DATASETS[key]


def _worker_shard(task: ShardTask) -> ShardResult:
    return bench_shard(task, _dataset(task.dataroot, task.version))


def run_shards(tasks: list[ShardTask], nusc: NuScenes, workers: int = 1,
               ray_address: str | None = None) -> Iterator[ShardResult]:
    """ShardResults in task order: in this process (workers 1), a forked process pool, or Ray tasks."""
    if workers < 1:
        raise StarVLMError(f"--workers must be >= 1, got {workers}")
    if not tasks:
        return iter(())
    _DATASETS[(tasks[0].dataroot, tasks[0].version)] = Dataset.of(nusc)
    if ray_address is not None:
        return _ray_results(tasks, ray_address, workers)
    if min(workers, len(tasks)) == 1:
        return map(_worker_shard, tasks)
    return _pool_results(tasks, workers)


def _pool_results(tasks: list[ShardTask], workers: int) -> Iterator[ShardResult]:
    """fork: the workers inherit the tables and the annotation index opened here instead of reading them again.
    OpenCV is set to one thread here, before the fork: a child must never touch a thread pool the parent had
    running (calling cv2.setNumThreads in a forked child deadlocks)."""
    import cv2

    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        with multiprocessing.get_context("fork").Pool(min(workers, len(tasks))) as pool:
            yield from pool.imap(_worker_shard, tasks)
    finally:
        cv2.setNumThreads(threads)


def _ray_results(tasks: list[ShardTask], address: str, workers: int) -> Iterator[ShardResult]:
    try:
        import ray
    except ImportError:
        raise StarVLMError("--ray needs Ray: pip install 'simradar-star-vlm[ray]'") from None
    started = not ray.is_initialized()
    if started:
        local = address == "local"
        ray.init(address=None if local else address, num_cpus=workers if local else None, include_dashboard=False,
                 log_to_driver=False, configure_logging=False)
    try:
        remote = ray.remote(num_cpus=1)(_ray_shard)
        refs = [remote.remote(t) for t in tasks]
        for ref in refs:
            yield ray.get(ref)
    finally:
        if started:
            ray.shutdown()


def _ray_shard(task: ShardTask) -> ShardResult:
    import cv2

    cv2.setNumThreads(1)  # a fresh process (not forked): one task per CPU, OpenCV's own threads would only compete
    return _worker_shard(task)
