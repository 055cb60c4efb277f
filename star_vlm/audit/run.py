"""`run_audit`: the pipeline on a simulated dataroot held against truth -> OUT/audit.json and OUT/*.png."""
from __future__ import annotations

import time
from pathlib import Path

from star_vlm.audit.collect import collect
from star_vlm.audit.plots import plot_filter_kinds, plot_precision_recall, plot_projection_errors
from star_vlm.audit.report import (
    SWEEP_DEPTH_MARGIN_M, SWEEP_RADIUS_PX, anno_label_metrics, filter_metrics, filter_sweep, projection_metrics,
    radar_label_metrics,
)
from star_vlm.audit.truth import KIND_NAMES, truth_root
from star_vlm.config import BenchConfig
from star_vlm.filters import FILTERS, get_filter
from star_vlm.jsonio import write_json
from star_vlm.outdir import check_out
from star_vlm.provenance import provenance

AUDIT_FILE = "audit.json"
NOTES = {
    "filter": "positive class = truth visible; scored on projected points whose truth camera_token is the keyframe "
              "camera; filter.<name>.* for every scored filter on the same points (configured = what the bench "
              "writes, oracle = keeps exactly the visible points, none = keeps all); survival_fraction = kept / "
              "projected per truth kind; range bins by radar range; qa_records_not_visible_fraction = share of the "
              "radar QA records the bench would write (radial velocity, and motion where dyn_prop is known) whose "
              "point is truly not visible; radial_velocity_mae_mps = label vs truth on the kept points; "
              "filter.<name>.seconds = its keep mask's wall time (lidar loading counted in the first lidar filter; "
              "null for the configured filter, whose verdict is the pipeline's own); "
              "lidar_keyframes_count = 0: the lidar filters had no lidar and kept every point",
    "radar_labels": "points kept by the configured filter; label = (x vx + y vy) / r from the pcd, truth = "
                    "radial_velocity_mps relative to the RADAR (the QA text says 'relative to the camera'); "
                    "oracle_floor = MAE of two-decimal truth answers scored against the two-decimal labels",
    "anno_labels": "boxes the bench queries (IoU filter, query point in image); truth = (v_box - v_camera) . u from "
                   "annotation_motion.json and ego_motion.json; box_velocity_only uses the true camera velocity, "
                   "isolating the devkit's finite-difference box velocity",
    "projection": "vehicle, scenery and under-body points; error = pipeline pixel vs true scatterer moved with its "
                  "body (constant v and yaw rate over the radar-camera offset) to the camera time; noise = pipeline vs "
                  "true point at z = 0; z0 = true z vs z = 0; time_offset = static-world vs moved point",
}


def run_audit(dataroot: str | Path, version: str, out: str | Path, cfg: BenchConfig = BenchConfig(),
              filters: tuple[str, ...] | None = None, overwrite: bool = False, run=None, lidar=None) -> dict:
    """Audit DATAROOT/VERSION (a simradar export) with config `cfg`, scoring the named filters (default: every
    registered one); write OUT/audit.json and plots (a non-empty OUT only with `overwrite`); return the report.
    run, lidar: a PipelineRun of this dataroot and cfg and the SharedLidarSource its pipeline read through (see
    `collect`), so that a caller who ran the pipeline reads each LIDAR_TOP sweep once."""
    t0 = time.perf_counter()
    dataroot = Path(dataroot)
    truth_root(dataroot)
    out = check_out(out, overwrite, "audit files")
    names = tuple(FILTERS) if filters is None else tuple(dict.fromkeys(get_filter(n).name for n in filters))
    data = collect(dataroot, version, cfg, names, run=run, lidar=lidar)
    radii = tuple(sorted(set(SWEEP_RADIUS_PX) | {cfg.filter.paper.radius_px}))
    margins = tuple(sorted(set(SWEEP_DEPTH_MARGIN_M) | {cfg.filter.paper.depth_margin_m}))
    sweep = filter_sweep(data.radar, "nearest", radii, margins)
    metrics = {"dataset.keyframes_audited_count": float(data.keyframes),
               "dataset.samples_skipped_count": float(len(data.skipped))}
    metrics |= filter_metrics(data, cfg, sweep)
    metrics |= radar_label_metrics(data)
    metrics |= anno_label_metrics(data)
    projection, errors_px = projection_metrics(data)
    metrics |= projection
    out.mkdir(parents=True, exist_ok=True)
    scored = names + ("oracle",)
    points = {n: (metrics[f"filter.{n}.recall"], metrics[f"filter.{n}.precision"]) for n in scored}
    plots = [
        plot_precision_recall(sweep, points, f"paper: N = {cfg.filter.paper.radius_px:g} px, "
                              f"tau = {cfg.filter.paper.depth_margin_m:g} m", out / "filter_precision_recall.png"),
        plot_projection_errors(errors_px, out / "projection_error_hist.png"),
        plot_filter_kinds(list(KIND_NAMES), {n: [metrics[f"filter.{n}.kind.{k}.survival_fraction"] for k in KIND_NAMES]
                                             for n in scored}, out / "filter_kinds.png"),
    ]
    metrics["timing.audit_seconds"] = time.perf_counter() - t0
    report = provenance(dataroot, version, cfg) | {
        "filter_name": get_filter(cfg.filter.name).name,
        "filters_scored": list(names),
        "filter_sweep_mode": "nearest",
        "filter_sweep": sweep,
        "metrics": dict(sorted(metrics.items())),
        "notes": NOTES,
        "plots": plots,
        "skipped_samples": [{"sample_token": s.sample_token, "reason": s.reason} for s in data.skipped],
    }
    write_json(out / AUDIT_FILE, report, indent=1)
    return report
