"""Audit numbers from the collected pipeline outputs and truth: one flat {name: number} mapping.

Names say what and in which unit: `..._px`, `..._mps`, `..._m`, `..._count`; precision, recall, F1, accuracy and
`..._fraction` are fractions in [0, 1]. A number with no data behind it (e.g. the survival rate of a kind that never
occurs) is NaN here and `null` in audit.json.
"""
from __future__ import annotations

import numpy as np

from star_vlm.audit.collect import AuditData, RadarPoints
from star_vlm.audit.metrics import binary_scores, confusion_matrix, distance_stats, error_stats
from star_vlm.audit.truth import KIND_NAMES
from star_vlm.config import BenchConfig
from star_vlm.filters import occlusion_keep_mask_batch
from star_vlm.labels import MOVING, STATIC, UNKNOWN
from star_vlm.qa.templates import round_velocity

SWEEP_RADIUS_PX = tuple(float(n) for n in range(5, 85, 5))  # N, 5..80 px
SWEEP_DEPTH_MARGIN_M = (0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0)  # tau
PHYSICAL_KINDS = (0, 1, 4)  # vehicle, scenery, under-body: a real surface at the truth position
MOTION_WORDS = {MOVING: "moving", STATIC: "static"}


RANGE_BINS_M = (0.0, 20.0, 40.0, 60.0, 80.0, np.inf)  # radar range bins of the per-filter scores


def _prefixed(prefix: str, values: dict) -> dict[str, float]:
    return {f"{prefix}.{k}": float(v) for k, v in values.items()}


def _errors(prefix: str, unit: str, predicted: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    s = error_stats(predicted, truth)
    return {f"{prefix}_mae_{unit}": s.mae, f"{prefix}_bias_{unit}": s.bias, f"{prefix}_rmse_{unit}": s.rmse,
            f"{prefix}_median_abs_{unit}": s.median_abs, f"{prefix}_p90_abs_{unit}": s.p90_abs,
            f"{prefix}_count": float(s.count)}


def _range_name(lo: float, hi: float) -> str:
    return f"{lo:g}_{hi:g}m" if np.isfinite(hi) else f"{lo:g}m_up"


def filter_sweep(radar: RadarPoints, mode: str = "nearest", radii_px=SWEEP_RADIUS_PX,
                 margins_m=SWEEP_DEPTH_MARGIN_M) -> list[dict[str, float]]:
    """Precision / recall / F1 of the paper's rule at every (N, tau), batched over keyframes, scored on points whose
    truth refers to the keyframe camera; the rule itself sees every projected point, as in `star-vlm bench`."""
    refers = radar.truth_refers_to_keyframe
    truth = radar.truth_visible[refers]
    rows = []
    for radius in radii_px:
        for margin in margins_m:
            kept = occlusion_keep_mask_batch(radar.uv_px, radar.depth_m, radar.keyframe, radius, margin, mode)[refers]
            s = binary_scores(kept, truth)
            rows.append({"radius_px": float(radius), "depth_margin_m": float(margin), "precision": s.precision,
                         "recall": s.recall, "f1": s.f1, "kept_count": float(kept.sum())})
    return rows


def qa_records_per_point(radar: RadarPoints, cfg: BenchConfig) -> np.ndarray:
    """(N,) radar QA records the bench writes for a kept point: radial velocity, and motion where dyn_prop is known."""
    motion = (radar.label_motion != UNKNOWN).astype(float) * ("motion" in cfg.prompt.tasks)
    return motion + float("radial_velocity" in cfg.prompt.tasks)


def scores_of(prefix: str, kept: np.ndarray, radar: RadarPoints, records: np.ndarray) -> dict[str, float]:
    """P / R / F1, survival per truth kind and per range bin, QA records on hidden points and label MAE of one
    keep mask (N,) over the points whose truth refers to the keyframe camera."""
    refers = radar.truth_refers_to_keyframe
    k, visible, kind = kept[refers], radar.truth_visible[refers], radar.truth_kind[refers]
    rng, rec = radar.range_m[refers], records[refers]
    out = _prefixed(prefix, binary_scores(k, visible).as_dict())
    out[f"{prefix}.kept_fraction"] = float(k.mean()) if len(k) else float("nan")
    for code, name in enumerate(KIND_NAMES):
        sel = kind == code
        out[f"{prefix}.kind.{name}.survival_fraction"] = float(k[sel].mean()) if sel.any() else float("nan")
    for lo, hi in zip(RANGE_BINS_M[:-1], RANGE_BINS_M[1:]):
        sel = (rng >= lo) & (rng < hi)
        s = binary_scores(k[sel], visible[sel])
        out |= {f"{prefix}.range.{_range_name(lo, hi)}.precision": s.precision,
                f"{prefix}.range.{_range_name(lo, hi)}.recall": s.recall,
                f"{prefix}.range.{_range_name(lo, hi)}.f1": s.f1,
                f"{prefix}.range.{_range_name(lo, hi)}.count": float(sel.sum())}
    written = rec * k
    out[f"{prefix}.qa_records_not_visible_fraction"] = (
        float(written[~visible].sum() / written.sum()) if written.sum() else float("nan"))
    label_v, truth_v = radar.label_radial_velocity_mps[refers][k], radar.truth_radial_velocity_mps[refers][k]
    out[f"{prefix}.radial_velocity_mae_mps"] = error_stats(label_v, truth_v).mae
    return out


def filter_metrics(data: AuditData, cfg: BenchConfig, sweep: list[dict[str, float]]) -> dict[str, float]:
    """Scores of the configured filter (`filter.configured.*`, `filter.kind.*`), of every scored filter
    (`filter.<name>.*`), of the oracle that keeps exactly the visible points, and the best point of the sweep."""
    radar = data.radar
    refers = radar.truth_refers_to_keyframe
    kept, visible, kind = radar.kept[refers], radar.truth_visible[refers], radar.truth_kind[refers]
    records = qa_records_per_point(radar, cfg)
    out = {"filter.paper.radius_px": cfg.filter.paper.radius_px,
           "filter.paper.depth_margin_m": cfg.filter.paper.depth_margin_m,
           "filter.scored_points_count": float(len(kept)),
           "filter.points_other_camera_count": float((~refers).sum()),
           "filter.lidar_keyframes_count": float(data.filters.lidar_keyframes)}
    out |= scores_of("filter.configured", radar.kept, radar, records)
    for name, mask in data.filters.kept.items():
        out |= scores_of(f"filter.{name}", mask, radar, records)
        out[f"filter.{name}.seconds"] = data.filters.seconds[name]
    out |= scores_of("filter.oracle", radar.truth_visible, radar, records)
    best = max(sweep, key=lambda r: -1.0 if np.isnan(r["f1"]) else r["f1"]) if sweep else None
    if best is not None:
        out |= {"filter.best.f1": best["f1"], "filter.best.precision": best["precision"],
                "filter.best.recall": best["recall"], "filter.best.radius_px": best["radius_px"],
                "filter.best.depth_margin_m": best["depth_margin_m"]}
    for code, name in enumerate(KIND_NAMES):
        sel = kind == code
        n, n_kept = int(sel.sum()), int(kept[sel].sum())
        out |= {f"filter.kind.{name}.projected_count": float(n), f"filter.kind.{name}.kept_count": float(n_kept),
                f"filter.kind.{name}.visible_count": float(visible[sel].sum()),
                f"filter.kind.{name}.survival_fraction": n_kept / n if n else float("nan"),
                f"filter.kind.{name}.kept_share_fraction": n_kept / kept.sum() if kept.sum() else float("nan")}
    return out


def _motion(prefix: str, label: np.ndarray, truth_moving: np.ndarray) -> dict[str, float]:
    known = label != UNKNOWN
    lab, tru = (label[known] == MOVING).astype(int), truth_moving[known].astype(int)
    cm = confusion_matrix(1 - tru, 1 - lab, 2)  # class 0 = moving, 1 = static
    out = {f"{prefix}.accuracy": float(np.mean(lab == tru)) if len(lab) else float("nan"),
           f"{prefix}.count": float(len(lab)), f"{prefix}.unknown_label_count": float((~known).sum())}
    for i, t in enumerate(("moving", "static")):
        for j, p in enumerate(("moving", "static")):
            out[f"{prefix}.confusion.truth_{t}.label_{p}_count"] = float(cm[i, j])
    return out


def _oracle_floor(label_mps: np.ndarray, truth_mps: np.ndarray) -> float:
    """MAE, m/s, that answers of exactly the truth (written with two decimals) score against the written labels."""
    if not len(label_mps):
        return float("nan")
    rounded = np.vectorize(round_velocity, otypes=[float])
    return float(np.mean(np.abs(rounded(truth_mps) - rounded(label_mps))))


def radar_label_metrics(data: AuditData) -> dict[str, float]:
    """Labels of the points the bench keeps (the configured filter), against truth."""
    radar = data.radar
    kept = radar.kept
    label_v = radar.label_radial_velocity_mps[kept]
    truth_v = radar.truth_radial_velocity_mps[kept]
    kind = radar.truth_kind[kept]
    out = _errors("radar_labels.radial_velocity", "mps", label_v, truth_v)
    out["radar_labels.oracle_floor_mae_mps"] = _oracle_floor(label_v, truth_v)
    out |= _motion("radar_labels.motion", radar.label_motion[kept], radar.truth_moving[kept])
    for code, name in enumerate(KIND_NAMES):
        sel = kind == code
        s = error_stats(label_v[sel], truth_v[sel])
        out |= {f"radar_labels.kind.{name}.radial_velocity_mae_mps": s.mae,
                f"radar_labels.kind.{name}.radial_velocity_bias_mps": s.bias,
                f"radar_labels.kind.{name}.count": float(s.count)}
    return out


def anno_label_metrics(data: AuditData) -> dict[str, float]:
    anno = data.anno
    label_v, truth_v = anno.label_radial_velocity_mps, anno.truth_radial_velocity_mps
    out = _errors("anno_labels.radial_velocity", "mps", label_v, truth_v)
    out |= _errors("anno_labels.box_velocity_only.radial_velocity", "mps", anno.label_box_only_mps,
                   truth_v)
    err = anno.box_velocity_error_mps
    out["anno_labels.box_velocity_error_xy_mae_mps"] = float(err.mean()) if len(err) else float("nan")
    out["anno_labels.oracle_floor_mae_mps"] = _oracle_floor(label_v, truth_v)
    out["anno_labels.boxes_without_velocity_count"] = float(data.boxes_without_velocity)
    out |= _motion("anno_labels.motion", anno.label_motion, anno.truth_moving)
    out |= _errors("ego_labels.speed", "mps", data.ego_label_speed_mps, data.ego_truth_speed_mps)
    return out


def projection_metrics(data: AuditData) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Pixel errors of the pipeline projection against the true scatterer pixels, split by cause; also the errors."""
    kind, uv, px = data.radar.truth_kind, data.radar.uv_px, data.radar.pixels
    use = np.isin(kind, PHYSICAL_KINDS) & px.in_front
    static, z0, moved = px.uv_static_px[use], px.uv_static_z0_px[use], px.uv_moved_px[use]
    errors = {"error": np.linalg.norm(uv[use] - moved, axis=1),
              "noise": np.linalg.norm(uv[use] - z0, axis=1),
              "z0": np.linalg.norm(z0 - static, axis=1),
              "time_offset": np.linalg.norm(static - moved, axis=1)}
    out = {"projection.moved_with_body_count": float(px.body_moved[use].sum())}
    for cause, values in errors.items():
        out |= {f"projection.{cause}_px_{stat}" if stat != "count" else f"projection.{cause}_count": float(v)
                for stat, v in distance_stats(values).items()}
    for code in PHYSICAL_KINDS:
        sel = kind[use] == code
        out[f"projection.kind.{KIND_NAMES[code]}.error_px_median"] = (
            float(np.median(errors["error"][sel])) if sel.any() else float("nan"))
    return out, errors
