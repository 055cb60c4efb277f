"""Projection error against the dataset's TRUE calibration, for pipeline-side calibration perturbations.

The audit places the true scatterer with the same (here: perturbed) calibration the pipeline used, which isolates
noise, missing height and time offset but hides a calibration error. This module projects the pipeline's points
with the perturbed config and the true scatterers with the recorded calibration (the same dataset read with the
perturbation switched off), through the audit's own `true_pixels` and truth readers.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from star_vlm.audit.metrics import distance_stats
from star_vlm.audit.projection_error import true_pixels
from star_vlm.audit.truth import radar_truth_path, read_annotation_motion, read_radar_truth
from star_vlm.config import BenchConfig, PerturbationSection
from star_vlm.data.loader import SkippedSample, iter_keyframes
from star_vlm.data.tables import open_nuscenes
from star_vlm.pipeline import radar_queries

PHYSICAL_KINDS = (0, 1, 4)  # vehicle, scenery, under-body: a real surface at the truth position


def true_calibration_errors_px(dataroot: str | Path, version: str, cfg: BenchConfig) -> np.ndarray:
    """(N,) pixel distance between each projected radar point (perturbed pipeline) and its true scatterer moved
    with its body to the camera time (true calibration), physical kinds only."""
    nusc = open_nuscenes(dataroot, version)
    anno_truth = read_annotation_motion(dataroot, version)
    clean = cfg.model_copy(update={"perturbation": PerturbationSection()})
    errors = []
    for item, reference in zip(iter_keyframes(nusc, cfg), iter_keyframes(nusc, clean)):
        if isinstance(item, SkippedSample) or isinstance(reference, SkippedSample):
            continue
        q = radar_queries(item, cfg)
        for i, sweep in enumerate(reference.sweeps):
            sel = q.projected.sweep_index == i
            truth = read_radar_truth(radar_truth_path(dataroot, cfg.radar.channel, Path(sweep.path).name))
            rows = q.projected.pcd_row[sel]
            pixels = true_pixels(truth.position_radar_m[rows], truth.instance_token[rows], sweep, reference,
                                 anno_truth)
            use = np.isin(truth.kind[rows], PHYSICAL_KINDS) & pixels.in_front
            errors.append(np.linalg.norm(q.projected.uv_px[sel][use] - pixels.uv_moved_px[use], axis=1))
    return np.concatenate(errors) if errors else np.zeros(0)


def true_calibration_metrics(dataroot: str | Path, version: str, cfg: BenchConfig) -> dict[str, float]:
    stats = distance_stats(true_calibration_errors_px(dataroot, version, cfg))
    return {f"projection_true_calibration.error_px_{k}" if k != "count" else "projection_true_calibration.count":
            float(v) for k, v in stats.items()}
