"""`run_audit`: the pipeline on a simulated dataroot held against truth -> OUT/audit.json and OUT/*.png."""
from __future__ import annotations

from pathlib import Path

import star_vlm
from star_vlm.audit.collect import collect
from star_vlm.audit.plots import plot_kind_survival, plot_precision_recall, plot_projection_errors
from star_vlm.audit.report import (
    SWEEP_DEPTH_MARGIN_M, SWEEP_RADIUS_PX, anno_label_metrics, filter_metrics, filter_mode, filter_sweep,
    projection_metrics, radar_label_metrics,
)
from star_vlm.audit.truth import KIND_NAMES, truth_root
from star_vlm.config import BenchConfig
from star_vlm.errors import StarVLMError
from star_vlm.jsonio import write_json

AUDIT_FILE = "audit.json"
NOTES = {
    "filter": "positive class = truth visible; scored on projected points whose truth camera_token is the keyframe "
              "camera; 'none' keeps every point; survival_fraction = kept / projected per truth kind",
    "radar_labels": "points kept by the occlusion filter; label = (x vx + y vy) / r from the pcd, truth = "
                    "radial_velocity_mps relative to the RADAR (the QA text says 'relative to the camera'); "
                    "oracle_floor = MAE of two-decimal truth answers scored against the two-decimal labels",
    "anno_labels": "boxes the bench queries (IoU filter, query point in image); truth = (v_box - v_camera) . u from "
                   "annotation_motion.json and ego_motion.json; box_velocity_only uses the true camera velocity, "
                   "isolating the devkit's finite-difference box velocity",
    "projection": "vehicle, scenery and under-body points; error = pipeline pixel vs true scatterer moved with its "
                  "body (constant v and yaw rate over the radar-camera offset) to the camera time; noise = pipeline vs "
                  "true point at z = 0; z0 = true z vs z = 0; time_offset = static-world vs moved point",
}


def run_audit(dataroot: str | Path, version: str, out: str | Path, cfg: BenchConfig = BenchConfig()) -> dict:
    """Audit DATAROOT/VERSION (a simradar export) with config `cfg`; write OUT/audit.json and plots; return it."""
    dataroot, out = Path(dataroot), Path(out)
    truth_root(dataroot)
    if out.exists() and not out.is_dir():
        raise StarVLMError(f"{out}: --out exists and is not a directory")
    data = collect(dataroot, version, cfg)
    mode = filter_mode(cfg)
    radii = tuple(sorted(set(SWEEP_RADIUS_PX) | {cfg.occlusion.radius_px}))
    margins = tuple(sorted(set(SWEEP_DEPTH_MARGIN_M) | {cfg.occlusion.depth_margin_m}))
    sweep = filter_sweep(data.radar, mode, radii, margins)
    metrics = {"dataset.keyframes_audited_count": float(len(data.radar)),
               "dataset.samples_skipped_count": float(len(data.skipped))}
    metrics |= filter_metrics(data, cfg, sweep)
    metrics |= radar_label_metrics(data)
    metrics |= anno_label_metrics(data)
    projection, errors_px = projection_metrics(data)
    metrics |= projection
    out.mkdir(parents=True, exist_ok=True)
    plots = [
        plot_precision_recall(sweep, (metrics["filter.paper.recall"], metrics["filter.paper.precision"]),
                              (metrics["filter.none.recall"], metrics["filter.none.precision"]),
                              f"N = {cfg.occlusion.radius_px:g} px, tau = {cfg.occlusion.depth_margin_m:g} m",
                              out / "filter_precision_recall.png"),
        plot_projection_errors(errors_px, out / "projection_error_hist.png"),
        plot_kind_survival(list(KIND_NAMES), [metrics[f"filter.kind.{k}.projected_count"] for k in KIND_NAMES],
                           [metrics[f"filter.kind.{k}.kept_count"] for k in KIND_NAMES], out / "filter_kinds.png"),
    ]
    report = {
        "schema_version": star_vlm.SCHEMA_VERSION,
        "star_vlm_version": star_vlm.__version__,
        "dataroot": str(dataroot),
        "version": version,
        "config": cfg.model_dump(mode="json"),
        "filter_sweep_mode": mode,
        "filter_sweep": sweep,
        "metrics": dict(sorted(metrics.items())),
        "notes": NOTES,
        "plots": plots,
        "skipped_samples": [{"sample_token": s.sample_token, "reason": s.reason} for s in data.skipped],
    }
    write_json(out / AUDIT_FILE, report, indent=1)
    return report
