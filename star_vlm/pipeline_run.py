"""`run_pipeline`: the STAR-Bench pipeline over a dataroot, once, as one `PipelineRun` that the bench writer, the
audits and the main job all consume.

The dataset is processed in batches of whole consecutive scenes (`batch_groups`: scenes joined until a batch holds
`BATCH_KEYFRAMES` keyframes): one `load_batch` and one pass of `radar_queries_batch`, `anno_queries_batch` and
`ego_labels_batch` per batch, and the parts are concatenated. Every step works row by row (a keyframe's numbers
never depend on the other keyframes of its batch; tests/pipeline checks batches of any size against the batch of
one), so a run sharded by scene over any number of workers gives the same bytes as one process. The keyframe
metadata (`KeyframeMetas`: scenes, camera frames, offsets into the batch's token columns) is built as columns, the
camera frames by `load_batch` from what its walk read (`Walked.cameras`); a keyframe's `KeyframeMeta`
(CameraFrames, file paths, instances) is made when the QA writer or an audit reads it.
"""
from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterator
from dataclasses import dataclass
from itertools import chain, groupby
from pathlib import Path

import numpy as np
from nuscenes.nuscenes import NuScenes

from star_vlm.config import BenchConfig
from star_vlm.data.batch import CameraColumns, KeyframeBatch, batch_from_records
from star_vlm.data.batch_loader import AnnotationIndex, Files, Walked, annotation_index, load_batch
from star_vlm.data.lidar import LidarSource
from star_vlm.data.loader import SkippedSample, ordered_samples, temporal_tokens
from star_vlm.data.records import CameraFrame
from star_vlm.data.tables import open_nuscenes, token_records
from star_vlm.pipeline import (
    AnnoQueriesBatch,
    RadarQueriesBatch,
    anno_queries_batch,
    ego_labels_batch,
    radar_queries_batch,
)
from star_vlm.provenance import provenance


@dataclass(frozen=True)
class KeyframeMeta:
    """What the QA writer needs of one keyframe beyond the arrays: names, image files, tokens."""

    scene_token: str
    scene_name: str
    sample_token: str
    camera: CameraFrame  # the keyframe camera
    frames: tuple[CameraFrame, ...]  # K temporal frames, oldest first; frames[-1] is `camera`
    sweep_tokens: tuple[str, ...]  # this keyframe's radar sweeps (keyframe sweep first)
    sweep_paths: tuple[str, ...]  # their pcd files
    instance_tokens: tuple[str, ...]  # one per annotation row of this keyframe (batch order)


@dataclass(frozen=True)
class KeyframeMetas:
    """The KeyframeMeta of every keyframe of a run as columns beside its batch: `metas[b]` (and iteration) builds
    keyframe b's KeyframeMeta when it is read, so the pipeline itself makes no Python object per keyframe."""

    batch: KeyframeBatch  # (B keyframes): sample, sweep and annotation tokens
    scenes: tuple[dict, ...]  # (B,) scene record of each keyframe
    frame_count: int  # K temporal frames per keyframe
    cameras: CameraColumns  # (B * K,) keyframe b's frames are rows b * K ... b * K + K - 1, oldest first
    sweep_offsets: np.ndarray  # (B + 1,) sweeps of keyframe b: batch.sweep_tokens[sweep_offsets[b]:sweep_offsets[b + 1]]
    ann_offsets: np.ndarray  # (B + 1,) its annotation rows, likewise in batch.ann_tokens
    prefix: str  # os.path.join(dataroot, ""), for the sweep paths
    sample_data: dict[str, dict]  # tables.token_records (shared, not copied)
    annotation_row: dict[str, int]  # sample_annotation token -> AnnotationIndex row (shared)
    instance_tokens: list[str]  # by AnnotationIndex row (shared)

    @staticmethod
    def of(batch: KeyframeBatch, scenes: tuple[dict, ...], frame_count: int, cameras: CameraColumns,
           prefix: str, sample_data: dict[str, dict], annotation_row: dict[str, int],
           instance_tokens: list[str]) -> "KeyframeMetas":
        bounds = np.arange(len(batch) + 1)
        return KeyframeMetas(batch, scenes, frame_count, cameras, np.searchsorted(batch.sweep_keyframe, bounds),
                             np.searchsorted(batch.ann_keyframe, bounds), prefix, sample_data, annotation_row,
                             instance_tokens)

    def __len__(self) -> int:
        return len(self.scenes)

    def __getitem__(self, b: int) -> KeyframeMeta:
        b = range(len(self))[b]  # IndexError past the end (iteration), negative b from the end
        batch, scene = self.batch, self.scenes[b]
        s = slice(int(self.sweep_offsets[b]), int(self.sweep_offsets[b + 1]))
        a = slice(int(self.ann_offsets[b]), int(self.ann_offsets[b + 1]))
        frames = tuple(map(self.cameras.frame, range(b * self.frame_count, (b + 1) * self.frame_count)))
        sweep_tokens = batch.sweep_tokens[s]
        return KeyframeMeta(scene["token"], scene["name"], batch.sample_tokens[b], frames[-1], frames, sweep_tokens,
                            tuple(self.prefix + self.sample_data[x]["filename"] for x in sweep_tokens),
                            tuple(map(self.instance_tokens.__getitem__,
                                      map(self.annotation_row.__getitem__, batch.ann_tokens[a]))))

    def __iter__(self) -> Iterator[KeyframeMeta]:
        return map(self.__getitem__, range(len(self)))


def keyframe_metas(nusc: NuScenes, index: AnnotationIndex, batch: KeyframeBatch, scenes: tuple[dict, ...],
                   chains: list[tuple[str, ...]], k: int) -> KeyframeMetas:
    """The KeyframeMetas of a batch: chains (B,) of K camera tokens each, oldest first, as camera columns."""
    tokens = list(chain.from_iterable(chains))
    if len(tokens) != k * len(chains):
        raise ValueError(f"every keyframe needs {k} camera frames, got chains of {sorted(set(map(len, chains)))}")
    return KeyframeMetas.of(batch, scenes, k, CameraColumns.of(nusc, tokens), os.path.join(nusc.dataroot, ""),
                            token_records(nusc, "sample_data"), index.row, index.instance_tokens)


@dataclass(frozen=True)
class PipelineRun:
    """Every usable keyframe of a dataroot through the pipeline, and the samples it skipped (with the file)."""

    dataroot: str
    version: str
    cfg: BenchConfig
    batch: KeyframeBatch  # (B keyframes)
    radar: RadarQueriesBatch
    anno: AnnoQueriesBatch
    ego_speed_mps: np.ndarray  # (B,) NaN where the sample has no ego poses to difference
    keyframes: KeyframeMetas  # (B,) read as KeyframeMeta
    skipped: tuple[SkippedSample, ...]  # in sample order

    def __len__(self) -> int:
        return len(self.keyframes)

    def provenance(self) -> dict:
        return provenance(self.dataroot, self.version, self.cfg)


BATCH_KEYFRAMES = 256  # per-batch set-up amortised (CPU per keyframe at 16 / 64 / 256 / 1600: 1.5 / 1.1 / 1.0 / 1.0)


def scene_groups(pairs: list[tuple[dict, dict]]) -> list[list[tuple[dict, dict]]]:
    """Consecutive (scene, sample) pairs of the same scene, in order (the shards of a sharded run)."""
    return [list(g) for _, g in groupby(pairs, key=lambda p: p[0]["token"])]


def batch_groups(pairs: list[tuple[dict, dict]], size: int = BATCH_KEYFRAMES) -> list[list[tuple[dict, dict]]]:
    """Whole consecutive scenes joined until a group holds at least `size` pairs (the last one may hold fewer)."""
    if size < 1:
        raise ValueError(f"batch size must be >= 1, got {size}")
    groups: list[list[tuple[dict, dict]]] = []
    current: list[tuple[dict, dict]] = []
    for scene in scene_groups(pairs):
        current.extend(scene)
        if len(current) >= size:
            groups.append(current)
            current = []
    return groups + [current] if current else groups


def run_pipeline(dataroot: str | Path, version: str, cfg: BenchConfig = BenchConfig(), *,
                 nusc: NuScenes | None = None, pairs: list[tuple[dict, dict]] | None = None,
                 index: AnnotationIndex | None = None, files: Files | None = None,
                 batch_keyframes: int = BATCH_KEYFRAMES, lidar: LidarSource | None = None) -> PipelineRun:
    """The pipeline over `pairs` (default: every sample of DATAROOT/VERSION in order), in `batch_groups`.

    nusc, index and files (the folder listings): per-dataroot state a caller running many shards opens once;
    lidar: the sweep source of the lidar filters (default LidarSource(nusc); the audit passes one that keeps what
    it read)."""
    nusc = open_nuscenes(dataroot, version) if nusc is None else nusc
    pairs = ordered_samples(nusc) if pairs is None else pairs
    index = annotation_index(nusc) if index is None else index
    files = Files(nusc.dataroot) if files is None else files
    lidar = LidarSource(nusc) if lidar is None else lidar
    parts = [_batch_run(nusc, group, cfg, index, files, str(dataroot), version, lidar)
             for group in batch_groups(pairs, batch_keyframes)]
    return concat_runs(parts or [_empty_run(nusc, index, cfg, str(dataroot), version)], str(dataroot), version, cfg)


def _batch_run(nusc: NuScenes, pairs: list, cfg: BenchConfig, index: AnnotationIndex, files: Files, dataroot: str,
               version: str, lidar: LidarSource) -> PipelineRun:
    walked = Walked()
    batch, skipped = load_batch(nusc, pairs, cfg, index, files, walked)
    radar, anno = radar_queries_batch(batch, cfg, lidar), anno_queries_batch(batch, cfg)
    scene_of = {s["token"]: sc for sc, s in pairs}
    scenes = tuple(map(scene_of.__getitem__, batch.sample_tokens))
    if walked.cameras is None:  # the reference loader's keyframes (perturbations): their chains are walked here
        chains = [tuple(temporal_tokens(nusc, t, cfg.frames.count, cfg.frames.stride, cfg.frames.at_scene_start))
                  for t in batch.camera_tokens]
        metas = keyframe_metas(nusc, index, batch, scenes, chains, cfg.frames.count)
    else:
        metas = KeyframeMetas.of(batch, scenes, cfg.frames.count, walked.cameras, os.path.join(nusc.dataroot, ""),
                                 token_records(nusc, "sample_data"), index.row, index.instance_tokens)
    return PipelineRun(dataroot, version, cfg, batch, radar, anno, ego_labels_batch(batch), metas, tuple(skipped))


def _offsets(parts: list[np.ndarray]) -> np.ndarray:
    """Concatenated (B_i + 1,) row offsets."""
    out, base = [], 0
    for o in parts:
        out.append(o[:-1] + base)
        base += int(o[-1])
    return np.concatenate(out + [np.array([base], dtype=np.int64)]).astype(np.int64)


def _concat(parts: list, shift: dict[str, list[int]]):
    """Field-wise concatenation of frozen dataclasses (tuples joined, arrays stacked, index fields shifted)."""
    fields = {}
    for f in dataclasses.fields(parts[0]):
        values = [getattr(p, f.name) for p in parts]
        if dataclasses.is_dataclass(values[0]):
            fields[f.name] = _concat(values, {})
        elif isinstance(values[0], tuple):
            fields[f.name] = tuple(chain.from_iterable(values))
        elif f.name in shift:
            fields[f.name] = np.concatenate([v + s for v, s in zip(values, shift[f.name])])
        else:
            fields[f.name] = np.concatenate(values)
    return type(parts[0])(**fields)


def concat_runs(parts: list[PipelineRun], dataroot: str, version: str, cfg: BenchConfig) -> PipelineRun:
    """One PipelineRun of consecutive parts (at least one; keyframes, sweeps, points and annotations renumbered)."""
    if len(parts) == 1:
        return parts[0]
    b0 = np.cumsum([0] + [len(p.batch) for p in parts[:-1]]).tolist()
    s0 = np.cumsum([0] + [len(p.batch.sweep_tokens) for p in parts[:-1]]).tolist()
    batch = _concat([p.batch for p in parts], {"sweep_keyframe": b0, "point_sweep": s0, "ann_keyframe": b0})
    radar = RadarQueriesBatch(
        np.concatenate([p.radar.keyframe + b for p, b in zip(parts, b0)]),
        _concat([p.radar.projected for p in parts], {}), np.concatenate([p.radar.kept for p in parts]),
        _concat([p.radar.labels for p in parts], {}), _offsets([p.radar.offsets for p in parts]))
    anno = AnnoQueriesBatch(
        np.concatenate([p.anno.keyframe + b for p, b in zip(parts, b0)]),
        _concat([p.anno.queries for p in parts], {}), _offsets([p.anno.offsets for p in parts]))
    first = parts[0].keyframes
    metas = KeyframeMetas.of(batch, tuple(chain.from_iterable(p.keyframes.scenes for p in parts)), first.frame_count,
                             _concat([p.keyframes.cameras for p in parts], {}), first.prefix, first.sample_data,
                             first.annotation_row, first.instance_tokens)
    return PipelineRun(dataroot, version, cfg, batch, radar, anno, np.concatenate([p.ego_speed_mps for p in parts]),
                       metas, tuple(s for p in parts for s in p.skipped))


def _empty_run(nusc: NuScenes, index: AnnotationIndex, cfg: BenchConfig, dataroot: str, version: str) -> PipelineRun:
    batch = batch_from_records([])
    return PipelineRun(dataroot, version, cfg, batch, radar_queries_batch(batch, cfg), anno_queries_batch(batch, cfg),
                       np.zeros(0), keyframe_metas(nusc, index, batch, (), [], cfg.frames.count), ())
