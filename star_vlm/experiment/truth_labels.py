"""QA records relabelled from the simulator's truth (read through `star_vlm.audit.truth`, files only).

Radar records keep only points that are truly visible in the camera (truth `visible`; the pipeline's occlusion
filter decides which points get a question, truth decides which ones should) and take the exact radial velocity and
motion of the scatterer; anno and ego records take the exact box motion, radial velocity and ego speed. Question
and images are unchanged, so the two training sets differ in their labels (and in the occluded radar points the
filter let through) only.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path, PurePosixPath
from typing import Sequence

from star_vlm.audit.truth import read_radar_truth, truth_for_qa_records, truth_root
from star_vlm.errors import StarVLMError
from star_vlm.evaluate.records import QARecord
from star_vlm.jsonio import read_json
from star_vlm.qa.templates import answer


def _visible(dataroot: Path, version: str, records: Sequence[QARecord]) -> dict[str, bool]:
    """{record id: truth `visible` of its radar point} for the radar records."""
    rows = read_json(Path(dataroot) / version / "sample_data.json", "nuScenes table 'sample_data'")
    filename = {r["token"]: r["filename"] for r in rows}
    cache: dict[str, object] = {}
    out: dict[str, bool] = {}
    for r in records:
        if r.source != "radar":
            continue
        if r.radar_token not in filename:
            raise StarVLMError(f"{dataroot / version / 'sample_data.json'}: no radar sample_data {r.radar_token!r} "
                               f"(QA record {r.id!r})")
        if r.radar_token not in cache:
            name = PurePosixPath(filename[r.radar_token])
            channel = name.parent.name
            cache[r.radar_token] = read_radar_truth(truth_root(dataroot) / channel / f"{name.stem}.npz")
        out[r.id] = bool(cache[r.radar_token].visible[r.point_index])
    return out


def truth_labelled(dataroot: str | Path, version: str, records: Sequence[QARecord]) -> list[QARecord]:
    """`records` with truth labels and answers; radar records of points not truly visible are dropped."""
    dataroot = Path(dataroot)
    truth = truth_for_qa_records(dataroot, version, [dataclasses.asdict(r) for r in records])
    visible = _visible(dataroot, version, records)
    out = []
    for r in records:
        if r.source == "radar" and not visible[r.id]:
            continue
        value = truth[r.id]
        out.append(dataclasses.replace(r, label=value if r.task == "motion" else float(value),
                                       answer=answer(r.task, value)))
    return out
