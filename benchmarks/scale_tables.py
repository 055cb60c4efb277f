"""A nuScenes-sized table set without simulating it: the scenes of a small dataroot copied N times under new tokens.

Every row of the per-scene tables (scene, sample, sample_data, ego_pose, sample_annotation, instance) is repeated
with `_c<k>` appended to each token it holds or refers to, and scene names get the same suffix; the shared tables
(sensor, calibration, category, attribute, visibility, log, map) are kept. File names are unchanged, so every copy
reads the same images and pcds: the tables, the walk and the per-keyframe work grow to paper scale, the disk does
not. Used by benchmarks/bench_pipeline.py and the sharding tests.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

PER_SCENE = ("scene", "sample", "sample_data", "ego_pose", "sample_annotation", "instance")
TOKEN_KEYS = {  # fields that hold a token of a per-scene table
    "scene": ("token", "first_sample_token", "last_sample_token"),
    "sample": ("token", "scene_token", "prev", "next"),
    "sample_data": ("token", "sample_token", "ego_pose_token", "prev", "next"),
    "ego_pose": ("token",),
    "sample_annotation": ("token", "sample_token", "instance_token", "prev", "next"),
    "instance": ("token", "first_annotation_token", "last_annotation_token"),
}


def replicate_scenes(src: str | Path, version: str, dst: str | Path, copies: int) -> Path:
    """DST/VERSION with the scenes of SRC/VERSION `copies` times; DST's data folders link to SRC's. Returns DST."""
    src, dst = Path(src), Path(dst)
    tables = {p.stem: json.loads(p.read_text()) for p in (src / version).glob("*.json")}
    out = dict(tables)
    for name in PER_SCENE:
        rows = []
        for k in range(copies):
            for row in tables[name]:
                row = dict(row)
                for key in TOKEN_KEYS[name]:
                    if row.get(key):
                        row[key] = f"{row[key]}_c{k}"
                if name == "scene":
                    row["name"] = f"{row['name']}_c{k}"
                rows.append(row)
        out[name] = rows
    (dst / version).mkdir(parents=True, exist_ok=True)
    for name, rows in out.items():
        (dst / version / f"{name}.json").write_text(json.dumps(rows))
    for folder in ("samples", "sweeps", "maps"):
        if (src / folder).exists() and not (dst / folder).exists():
            os.symlink((src / folder).resolve(), dst / folder)
    return dst
