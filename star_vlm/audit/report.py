"""Audit numbers from the collected pipeline outputs and truth: one flat {name: number} mapping.

Names say what and in which unit: `..._px`, `..._mps`, `..._m`, `..._count`; precision, recall, F1, accuracy and
`..._fraction` are fractions in [0, 1]. A number with no data behind it (e.g. the survival rate of a kind that never
occurs) is NaN here and `null` in audit.json.
"""
from __future__ import annotations

import numpy as np

from star_vlm.audit.collect import AuditData, RadarKeyframe
from star_vlm.audit.metrics import binary_scores, confusion_matrix, distance_stats, error_stats
from star_vlm.audit.truth import KIND_NAMES
from star_vlm.config import BenchConfig
from star_vlm.filters import occlusion_keep_mask
from star_vlm.labels import MOVING, STATIC, UNKNOWN
from star_vlm.qa.templates import round_velocity

SWEEP_RADIUS_PX = tuple(float(n) for n in range(5, 85, 5))  # N, 5..80 px
SWEEP_DEPTH_MARGIN_M = (0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0)  # tau
PHYSICAL_KINDS = (0, 1, 4)  # vehicle, scenery, under-body: a real surface at the truth position
MOTION_WORDS = {MOVING: "moving", STATIC: "static"}


def _cat(keyframes: list, name: str) -> np.ndarray:
    return np.concatenate([getattr(k, name) for k in keyframes])


def _prefixed(prefix: str, values: dict) -> dict[str, float]:
    return {f"{prefix}.{k}": float(v) for k, v in values.items()}


def _errors(prefix: str, unit: str, predicted: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    s = error_stats(predicted, truth)
    return {f"{prefix}_mae_{unit}": s.mae, f"{prefix}_bias_{unit}": s.bias, f"{prefix}_rmse_{unit}": s.rmse,
            f"{prefix}_median_abs_{unit}": s.median_abs, f"{prefix}_p90_abs_{unit}": s.p90_abs,
            f"{prefix}_count": float(s.count)}


def filter_mode(cfg: BenchConfig) -> str:
    """The filter rule swept: the configured one, or the paper's 'nearest' when the filter is configured off."""
    return "nearest" if cfg.occlusion.mode == "off" else cfg.occlusion.mode


def filter_sweep(radar: list[RadarKeyframe], mode: str, radii_px=SWEEP_RADIUS_PX,
                 margins_m=SWEEP_DEPTH_MARGIN_M) -> list[dict[str, float]]:
    """Precision / recall / F1 of the pipeline's occlusion filter at every (N, tau), points whose truth refers to
    the keyframe camera; the filter itself sees every projected point of the keyframe, as in `star-vlm bench`."""
    truth = _cat(radar, "truth_visible")[_cat(radar, "truth_refers_to_keyframe")]
    rows = []
    for radius in radii_px:
        for margin in margins_m:
            kept = np.concatenate([occlusion_keep_mask(k.uv_px, k.depth_m, radius, margin, mode)
                                   [k.truth_refers_to_keyframe] for k in radar])
            s = binary_scores(kept, truth)
            rows.append({"radius_px": float(radius), "depth_margin_m": float(margin), "precision": s.precision,
                         "recall": s.recall, "f1": s.f1, "kept_count": float(kept.sum())})
    return rows


def filter_metrics(data: AuditData, cfg: BenchConfig, sweep: list[dict[str, float]]) -> dict[str, float]:
    refers = _cat(data.radar, "truth_refers_to_keyframe")
    kept, visible = _cat(data.radar, "kept")[refers], _cat(data.radar, "truth_visible")[refers]
    kind = _cat(data.radar, "truth_kind")[refers]
    out = {"filter.paper.radius_px": cfg.occlusion.radius_px,
           "filter.paper.depth_margin_m": cfg.occlusion.depth_margin_m,
           "filter.scored_points_count": float(len(kept)),
           "filter.points_other_camera_count": float((~refers).sum())}
    out |= _prefixed("filter.paper", binary_scores(kept, visible).as_dict())
    out |= _prefixed("filter.none", binary_scores(np.ones_like(visible), visible).as_dict())
    best = max(sweep, key=lambda r: -1.0 if np.isnan(r["f1"]) else r["f1"])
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
    """Labels of the points the bench keeps (occlusion filter at the configured N, tau), against truth."""
    kept = _cat(data.radar, "kept")
    label_v = _cat(data.radar, "label_radial_velocity_mps")[kept]
    truth_v = _cat(data.radar, "truth_radial_velocity_mps")[kept]
    kind = _cat(data.radar, "truth_kind")[kept]
    out = _errors("radar_labels.radial_velocity", "mps", label_v, truth_v)
    out["radar_labels.oracle_floor_mae_mps"] = _oracle_floor(label_v, truth_v)
    out |= _motion("radar_labels.motion", _cat(data.radar, "label_motion")[kept],
                   _cat(data.radar, "truth_moving")[kept])
    for code, name in enumerate(KIND_NAMES):
        sel = kind == code
        s = error_stats(label_v[sel], truth_v[sel])
        out |= {f"radar_labels.kind.{name}.radial_velocity_mae_mps": s.mae,
                f"radar_labels.kind.{name}.radial_velocity_bias_mps": s.bias,
                f"radar_labels.kind.{name}.count": float(s.count)}
    return out


def anno_label_metrics(data: AuditData) -> dict[str, float]:
    label_v, truth_v = _cat(data.anno, "label_radial_velocity_mps"), _cat(data.anno, "truth_radial_velocity_mps")
    out = _errors("anno_labels.radial_velocity", "mps", label_v, truth_v)
    out |= _errors("anno_labels.box_velocity_only.radial_velocity", "mps", _cat(data.anno, "label_box_only_mps"),
                   truth_v)
    err = _cat(data.anno, "box_velocity_error_mps")
    out["anno_labels.box_velocity_error_xy_mae_mps"] = float(err.mean()) if len(err) else float("nan")
    out["anno_labels.oracle_floor_mae_mps"] = _oracle_floor(label_v, truth_v)
    out["anno_labels.boxes_without_velocity_count"] = float(data.boxes_without_velocity)
    out |= _motion("anno_labels.motion", _cat(data.anno, "label_motion"), _cat(data.anno, "truth_moving"))
    out |= _errors("ego_labels.speed", "mps", data.ego_label_speed_mps, data.ego_truth_speed_mps)
    return out


def projection_metrics(data: AuditData) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Pixel errors of the pipeline projection against the true scatterer pixels, split by cause; also the errors."""
    kind = _cat(data.radar, "truth_kind")
    uv = _cat(data.radar, "uv_px")
    px = [k.pixels for k in data.radar]
    cat = lambda name: np.concatenate([getattr(p, name) for p in px])  # noqa: E731
    use = np.isin(kind, PHYSICAL_KINDS) & cat("in_front")
    static, z0, moved = cat("uv_static_px")[use], cat("uv_static_z0_px")[use], cat("uv_moved_px")[use]
    errors = {"error": np.linalg.norm(uv[use] - moved, axis=1),
              "noise": np.linalg.norm(uv[use] - z0, axis=1),
              "z0": np.linalg.norm(z0 - static, axis=1),
              "time_offset": np.linalg.norm(static - moved, axis=1)}
    out = {"projection.moved_with_body_count": float(cat("body_moved")[use].sum())}
    for cause, values in errors.items():
        out |= {f"projection.{cause}_px_{stat}" if stat != "count" else f"projection.{cause}_count": float(v)
                for stat, v in distance_stats(values).items()}
    for code in PHYSICAL_KINDS:
        sel = kind[use] == code
        out[f"projection.kind.{KIND_NAMES[code]}.error_px_median"] = (
            float(np.median(errors["error"][sel])) if sel.any() else float("nan"))
    return out, errors
