"""Baseline predictions as raw answer texts, so `star_vlm.evaluate.metrics.score` treats them like a model's.

- prior: the best constant answer per source and task: the training split's median velocity (the constant that
  minimises the MAE) and its majority motion class (the constant that maximises accuracy);
- oracle: the exact truth of a simulated dataset (shows the noise floor of radar labels);
- flow: the language-free optical-flow baseline of `star_vlm.baselines.flow`.
"""
from __future__ import annotations

from collections import Counter
from typing import Mapping, Sequence

import cv2
import numpy as np
from tqdm import tqdm

from star_vlm.baselines.flow import FlowGeometry, dense_flow_px, estimate_at_pixel, estimate_ego_forward_m
from star_vlm.errors import StarVLMError
from star_vlm.evaluate.records import QARecord
from star_vlm.qa.templates import answer


def label_number(record: QARecord) -> float:
    """The numeric label of a velocity record (`label_value` where the record carries one, else `label`), m/s."""
    value = getattr(record, "label_value", None)
    return float(record.label if value is None else value)


def prior_constants(train: Sequence[QARecord]) -> dict[tuple[str, str], str | float]:
    """{(source, task): best constant}: the median velocity (minimises the MAE) and the majority motion class
    (maximises accuracy) of the training records of that source and task."""
    constant: dict[tuple[str, str], str | float] = {}
    for key in sorted({(r.source, r.task) for r in train}):
        group = [r for r in train if (r.source, r.task) == key]
        if key[1] == "motion":
            counts = Counter(r.label for r in group)
            constant[key] = max(sorted(counts), key=lambda label: counts[label])  # ties: alphabetical, stable
        else:
            constant[key] = float(np.median([label_number(r) for r in group]))
    return constant


def prior_predictions(train: Sequence[QARecord], records: Sequence[QARecord]) -> dict[str, str]:
    """Answer every record with the best constant of its source and task (`prior_constants` of `train`)."""
    constant = prior_constants(train)
    missing = sorted({(r.source, r.task) for r in records} - set(constant))
    if missing:
        raise StarVLMError("prior baseline: the training records have no labels for "
                           + ", ".join(f"{s}/{t}" for s, t in missing))
    return {r.id: answer(r.task, constant[(r.source, r.task)]) for r in records}


def oracle_predictions(records: Sequence[QARecord], truth: Mapping[str, str | float]) -> dict[str, str]:
    """Answer every record with its exact truth value (records without truth are left out)."""
    return {r.id: answer(r.task, truth[r.id]) for r in records if r.id in truth}


def _gray(path: str) -> np.ndarray:
    image = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise StarVLMError(f"{path}: image missing or not decodable")
    return image


# Height above the road of the queried point when no ground-contact row is found: radar detections have z = 0 in
# the radar frame, i.e. lie at the radar's mounting height (nuScenes RADAR_FRONT: 0.5 m); anno queries are box
# centres moved to 0.3 m above the box bottom (the paper).
QUERY_HEIGHT_M = {"radar": 0.5, "anno": 0.3}


def flow_predictions(records: Sequence[QARecord], camera_height_m: float = 1.51,
                     moving_threshold_mps: float = 2.0, show_progress: bool = True) -> dict[str, str]:
    """Optical-flow answers from the last two frames of each record (the unmarked keyframe and the frame before).

    Flow is computed once per keyframe and shared by all of its queries.
    """
    for r in records:
        if len(r.images) < 2 or r.intrinsic_px is None or len(r.frame_timestamps_us) != len(r.images) or not r.clean_image:
            raise StarVLMError(f"flow baseline: record {r.id!r} needs >= 2 frames, 'intrinsic_px', "
                               "'frame_timestamps_us' and 'clean_image' (written by star-vlm bench)")
    by_frame: dict[str, list[QARecord]] = {}
    for r in records:
        by_frame.setdefault(r.clean_image, []).append(r)
    out: dict[str, str] = {}
    for clean, group in tqdm(by_frame.items(), desc="flow baseline", unit="keyframe", disable=not show_progress):
        first = group[0]
        fx, fy, cx, cy = first.intrinsic_px
        geometry = FlowGeometry(fx, fy, cx, cy, camera_height_m)
        dt_s = (first.frame_timestamps_us[-1] - first.frame_timestamps_us[-2]) * 1e-6
        flow_px = dense_flow_px(_gray(first.images[-2]), _gray(clean))
        forward_m = estimate_ego_forward_m(flow_px, geometry)
        for r in group:
            if r.task == "ego_velocity":
                out[r.id] = answer(r.task, forward_m / dt_s)
                continue
            est = estimate_at_pixel(flow_px, r.pixel[0], r.pixel[1], geometry, forward_m, dt_s, moving_threshold_mps,
                                    point_height_m=QUERY_HEIGHT_M.get(r.source, 0.0))
            value = ("moving" if est.moving else "static") if r.task == "motion" else est.radial_velocity_mps
            out[r.id] = answer(r.task, value)
    return out
