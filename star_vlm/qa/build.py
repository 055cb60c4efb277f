"""`build_bench`: a nuScenes-format dataroot -> OUT/qa_{radar,anno,ego}.jsonl, OUT/images/, OUT/bench_summary.json.

The work is sharded by scene (star_vlm.qa.shards): each shard runs the pipeline on its scene, writes its images
under OUT/images/ and returns its JSONL lines; one merge step here writes the three files in scene order, so the
output is the same bytes for any number of workers and either backend (local processes or Ray).

A sample that cannot be used is skipped with a one-line `SkippedSampleWarning` naming the file at fault and listed
with its file and reason in the summary; if no sample at all can be used the run fails with the first reason and
leaves no QA files.
"""
from __future__ import annotations

import json
import sys
import warnings
from collections import Counter
from pathlib import Path

from tqdm import tqdm

from star_vlm.config import BenchConfig
from star_vlm.data.loader import SkippedSample, ordered_samples
from star_vlm.data.tables import open_nuscenes
from star_vlm.errors import StarVLMError
from star_vlm.jsonio import write_json
from star_vlm.outdir import check_out
from star_vlm.pipeline_run import PipelineRun, scene_groups
from star_vlm.provenance import provenance
from star_vlm.qa.records import QA_FILES, JsonlWriter
from star_vlm.qa.shards import ShardResult, ShardTask, run_shards, write_run
from star_vlm.qa.splits import assign_splits, split_mode

SUMMARY_FILE = "bench_summary.json"


class SkippedSampleWarning(UserWarning):
    """A sample was left out of the bench; the summary lists it with the file and the reason."""


def skip_message(s: SkippedSample) -> str:
    """One line: which sample, which file, why (the reason itself starts with the file where it names one)."""
    return f"sample {s.sample_token} skipped: {s.reason}"


def build_bench(dataroot: str | Path, version: str, out: str | Path, cfg: BenchConfig = BenchConfig(),
                overwrite: bool = False, limit: int | None = None, progress: bool = True, workers: int = 1,
                ray_address: str | None = None, materialize: bool = False, run: PipelineRun | None = None) -> dict:
    """Write the bench; return the summary (also written to OUT/bench_summary.json).

    workers: local processes (sharded by scene); ray_address: run the shards on a Ray cluster instead ('auto' for
    a running one, 'local' to start one here); materialize: also write every marked keyframe as a JPEG file;
    run: an already computed PipelineRun of this dataroot and config (the main job), used instead of re-running it.
    """
    out = Path(out)
    check_out(out, overwrite, "QA files")
    nusc = open_nuscenes(dataroot, version)
    splits = assign_splits([s["name"] for s in nusc.scene], version, cfg.split)
    writer = JsonlWriter(out)
    counts: Counter = Counter()
    skipped: list[SkippedSample] = []
    used = 0
    try:
        if run is not None:
            order = {s["token"]: i for i, (_, s) in enumerate(ordered_samples(nusc))}
            results = iter([write_run(run, splits, out, materialize, order)])
            shards = 1
        else:
            pairs = ordered_samples(nusc)[:limit]
            groups = scene_groups(pairs)
            tasks = [ShardTask(str(dataroot), version, cfg, str(out), tuple(s["token"] for _, s in g),
                               splits[g[0][0]["name"]], materialize) for g in groups]
            results, shards = run_shards(tasks, nusc, workers, ray_address), len(tasks)
        for result in tqdm(results, total=shards, desc="bench scenes", disable=not progress, file=sys.stderr):
            used += _merge(result, writer, counts, skipped)
        if used == 0:
            first = skipped[0].reason if skipped else "the dataset has no samples"
            raise StarVLMError(f"{Path(dataroot) / version}: no usable sample ({len(skipped)} skipped; first: {first})")
    except BaseException:
        writer.abort()
        raise
    writer.commit()
    summary = {
        **provenance(dataroot, version, cfg),
        "split_mode": split_mode(version, cfg.split),
        "scene_splits": dict(sorted(splits.items())),
        "keyframes_used": used,
        "skipped": len(skipped),
        "skipped_samples": [s.as_dict() for s in skipped],
        "records": dict(sorted(writer.counts.items())),
        "files": dict(QA_FILES),
        "marked_images": "materialized" if materialize else "drawn on read (star_vlm.qa.frames; --materialize)",
        "counts": dict(sorted(counts.items())),
    }
    write_json(out / SUMMARY_FILE, summary)
    return summary


def _merge(result: ShardResult, writer: JsonlWriter, counts: Counter, skipped: list[SkippedSample]) -> int:
    """Append one shard's lines and counts (shards arrive in scene order); warn once per skipped sample."""
    for source, text in result.lines.items():
        writer.write_text(source, text)
    writer.counts.update(result.record_counts)
    counts.update(result.counts)
    for s in result.skipped:
        warnings.warn(skip_message(s), SkippedSampleWarning, stacklevel=3)
    skipped.extend(result.skipped)
    return result.used
