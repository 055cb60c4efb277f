"""`build_bench`: a nuScenes-format dataroot -> OUT/qa_{radar,anno,ego}.jsonl, OUT/images/, OUT/bench_summary.json.

A sample that cannot be used is skipped with a `SkippedSampleWarning` and listed with its reason in the summary;
if no sample at all can be used the run fails with the first reason and leaves no QA files.
"""
from __future__ import annotations

import json
import sys
import warnings
from collections import Counter
from pathlib import Path

from tqdm import tqdm

import star_vlm
from star_vlm.config import BenchConfig
from star_vlm.data.loader import SampleError, SkippedSample, iter_keyframes
from star_vlm.data.tables import open_nuscenes
from star_vlm.errors import StarVLMError
from star_vlm.pipeline import anno_queries, ego_label, radar_queries
from star_vlm.qa.images import ImageStore, write_bytes_atomic
from star_vlm.qa.records import QA_FILES, JsonlWriter, KeyframeQA
from star_vlm.qa.splits import assign_splits, split_mode

SUMMARY_FILE = "bench_summary.json"


class SkippedSampleWarning(UserWarning):
    """A sample was left out of the bench; the summary lists it with the reason."""


def _check_out(out: Path, overwrite: bool) -> None:
    if out.exists() and not out.is_dir():
        raise StarVLMError(f"{out}: --out exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise StarVLMError(f"{out}: output directory is not empty (pass --overwrite to replace its QA files)")


def build_bench(dataroot: str | Path, version: str, out: str | Path, cfg: BenchConfig = BenchConfig(),
                overwrite: bool = False, limit: int | None = None, progress: bool = True) -> dict:
    """Write the bench; return the summary (also written to OUT/bench_summary.json)."""
    out = Path(out)
    _check_out(out, overwrite)
    nusc = open_nuscenes(dataroot, version)
    splits = assign_splits([s["name"] for s in nusc.scene], version, cfg.split)
    images, writer = ImageStore(out, cfg), JsonlWriter(out)
    counts: Counter = Counter()
    skipped: list[SkippedSample] = []
    used = 0
    total = len(nusc.sample) if limit is None else min(limit, len(nusc.sample))
    keyframes = iter_keyframes(nusc, cfg)
    try:
        for item in tqdm(keyframes, total=total, desc="bench keyframes", disable=not progress, file=sys.stderr):
            if used + len(skipped) >= total:
                break
            if isinstance(item, SkippedSample):
                skipped.append(item)
                warnings.warn(f"sample {item.sample_token} skipped: {item.reason}", SkippedSampleWarning, stacklevel=2)
                continue
            try:
                qa = KeyframeQA(item, splits[item.scene_name], cfg, images)
                records = []
                if "radar" in cfg.prompt.sources:
                    records += qa.radar(radar_queries(item, cfg), counts)
                if "anno" in cfg.prompt.sources:
                    records += qa.anno(anno_queries(item, cfg), counts)
                records += qa.ego(ego_label(item))
            except SampleError as exc:
                skipped.append(SkippedSample(item.sample_token, str(exc)))
                warnings.warn(f"sample {item.sample_token} skipped: {exc}", SkippedSampleWarning, stacklevel=2)
                continue
            writer.write(records)
            counts[f"ego_velocity_source/{item.ego_velocity_source}"] += 1
            used += 1
        if used == 0:
            first = skipped[0].reason if skipped else "the dataset has no samples"
            raise StarVLMError(f"{Path(dataroot) / version}: no usable sample ({len(skipped)} skipped; first: {first})")
    except BaseException:
        writer.abort()
        raise
    writer.commit()
    summary = {
        "schema_version": star_vlm.SCHEMA_VERSION,
        "star_vlm_version": star_vlm.__version__,
        "dataroot": str(dataroot),
        "version": version,
        "config": cfg.model_dump(mode="json"),
        "split_mode": split_mode(version, cfg.split),
        "scene_splits": dict(sorted(splits.items())),
        "keyframes_used": used,
        "skipped": len(skipped),
        "skipped_samples": [{"sample_token": s.sample_token, "reason": s.reason} for s in skipped],
        "records": dict(sorted(writer.counts.items())),
        "files": dict(QA_FILES),
        "counts": dict(sorted(counts.items())),
    }
    write_bytes_atomic(out / SUMMARY_FILE, (json.dumps(summary, indent=2, sort_keys=True) + "\n").encode())
    return summary
