"""STAR-Bench metrics: motion accuracy and balanced accuracy (mean recall of 'moving' and 'static'), velocity MAE
(m/s) and Spearman rank correlation with the reference, na_rate and counts, per source and by range / |v| bins.

Rules: an unparseable answer is wrong for accuracy, left out of the MAE, and counted in `na_rate`; a MAE with no
parsed answer is None (a table's "N/A"). The same metrics are computed against the record labels and, when a
truth mapping {id: exact value} is given (sim audits), against the truth for the records it covers.
"""
from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from star_vlm import SCHEMA_VERSION
from star_vlm.errors import StarVLMError
from star_vlm.evaluate.parse import parse_answer
from star_vlm.evaluate.records import SOURCES, QARecord

RANGE_BINS_M = (0.0, 10.0, 20.0, 30.0, 50.0, float("inf"))
SPEED_BINS_MPS = (0.0, 0.5, 2.0, 5.0, 10.0, float("inf"))


def _bin_names(edges: Sequence[float]) -> list[str]:
    return [f"{lo:g}-{hi:g}" if np.isfinite(hi) else f"{lo:g}+" for lo, hi in zip(edges[:-1], edges[1:])]


def _mae_by_bin(values: np.ndarray, err: np.ndarray, parsed: np.ndarray, edges: Sequence[float]) -> dict[str, Any]:
    """{bin: {n, n_parsed, mae_mps}} for `values` (N,) binned by `edges`; NaN values (no distance) are skipped."""
    out = {}
    for name, lo, hi in zip(_bin_names(edges), edges[:-1], edges[1:]):
        inside = (values >= lo) & (values < hi)
        use = inside & parsed
        out[name] = {"n": int(inside.sum()), "n_parsed": int(use.sum()),
                     "mae_mps": float(err[use].mean()) if use.any() else None}
    return out


def _motion_metrics(truth: list[str], pred: list[str | None]) -> dict[str, Any]:
    t = np.array(truth, dtype=object)
    p = np.array(pred, dtype=object)
    parsed = p != None  # noqa: E711  (elementwise test on an object array)
    recalls = [float((p[t == c] == c).mean()) for c in ("moving", "static") if (t == c).any()]
    return {"n": len(t), "n_parsed": int(parsed.sum()), "accuracy": float((p == t).mean()),
            "balanced_accuracy": float(np.mean(recalls)), "na_rate": float(1.0 - parsed.mean()),
            "n_moving": int((t == "moving").sum()), "n_static": int((t == "static").sum())}


def _velocity_metrics(truth: list[float], pred: list[float | None], distance_m: list[float | None],
                      bins: bool) -> dict[str, Any]:
    t = np.asarray(truth, dtype=float)
    p = np.array([np.nan if v is None else v for v in pred], dtype=float)
    parsed = ~np.isnan(p)
    err = np.abs(np.where(parsed, p, 0.0) - t)
    out: dict[str, Any] = {"n": len(t), "n_parsed": int(parsed.sum()),
                           "mae_mps": float(err[parsed].mean()) if parsed.any() else None,
                           "spearman": spearman(t[parsed], p[parsed]), "na_rate": float(1.0 - parsed.mean())}
    if bins:
        d = np.array([np.nan if v is None else v for v in distance_m], dtype=float)
        out["by_range_m"] = _mae_by_bin(d, err, parsed, RANGE_BINS_M)
        out["by_abs_v_mps"] = _mae_by_bin(np.abs(t), err, parsed, SPEED_BINS_MPS)
    return out


def _ranks(x: np.ndarray) -> np.ndarray:
    """Ranks 0..n-1 with ties given their mean rank."""
    order = np.argsort(x, kind="stable")
    ranks = np.empty(len(x), float)
    ranks[order] = np.arange(len(x))
    _, inverse, counts = np.unique(x, return_inverse=True, return_counts=True)
    sums = np.bincount(inverse, weights=ranks)
    return (sums / counts)[inverse]


def spearman(a: np.ndarray, b: np.ndarray) -> float | None:
    """Spearman rank correlation of two (N,) arrays; None with fewer than 3 pairs or a constant side."""
    if len(a) < 3:
        return None
    ra, rb = _ranks(np.asarray(a, float)), _ranks(np.asarray(b, float))
    if ra.std() == 0 or rb.std() == 0:
        return None
    return float(np.corrcoef(ra, rb)[0, 1])


def _group_metrics(items: list[tuple[QARecord, str | float, str | float | None]]) -> dict[str, Any]:
    """Metrics per task over (record, reference value, parsed prediction) triples."""
    out: dict[str, Any] = {}
    for task in ("motion", "radial_velocity", "ego_velocity"):
        rows = [(r, ref, p) for r, ref, p in items if r.task == task]
        if not rows:
            continue
        refs = [ref for _, ref, _ in rows]
        preds = [p for _, _, p in rows]
        if task == "motion":
            out[task] = _motion_metrics(refs, preds)
        else:
            out[task] = _velocity_metrics(refs, preds, [r.distance_m for r, _, _ in rows],
                                          bins=task == "radial_velocity")
    return out


def _by_source(items: list[tuple[QARecord, str | float, str | float | None]]) -> dict[str, Any]:
    out = {"all": _group_metrics(items)}
    for source in SOURCES:
        subset = [it for it in items if it[0].source == source]
        if subset:
            out[source] = _group_metrics(subset)
    return out


def _check_ids(records: Sequence[QARecord], predictions: Mapping[str, str], allow_missing: bool) -> None:
    ids = {r.id for r in records}
    unknown = [k for k in predictions if k not in ids]
    if unknown:
        raise StarVLMError(f"predictions: {len(unknown)} id(s) not in the QA file, e.g. {unknown[:3]}")
    missing = [r.id for r in records if r.id not in predictions]
    if missing and not allow_missing:
        raise StarVLMError(f"predictions: {len(missing)} QA id(s) have no prediction, e.g. {missing[:3]} "
                           "(pass allow_missing to count them as unparseable)")


def _check_truth(records: Sequence[QARecord], truth: Mapping[str, str | float]) -> None:
    by_id = {r.id: r for r in records}
    for key, value in truth.items():
        rec = by_id.get(key)
        if rec is None:
            continue
        ok = value in ("moving", "static") if rec.task == "motion" else isinstance(value, (int, float))
        if not ok:
            raise StarVLMError(f"truth: id {key!r} ({rec.task}) has value {value!r}")


def score(records: Sequence[QARecord], predictions: Mapping[str, str],
          truth: Mapping[str, str | float] | None = None, allow_missing: bool = False) -> dict[str, Any]:
    """metrics.json content for raw predictions {id: text} on `records`, against labels and optionally truth.

    Layout: {"label": {"all"|"radar"|"anno"|"ego": {task: metrics}}, "truth": {...} (only with truth),
    "counts": {...}}. Velocity metrics are in m/s; radial velocity adds MAE by range (m) and by |v| (m/s) bins.
    """
    if not records:
        raise StarVLMError("score: no QA records")
    _check_ids(records, predictions, allow_missing)
    parsed = {r.id: parse_answer(r.task, predictions.get(r.id, "")) for r in records}
    label_items = [(r, r.label, parsed[r.id]) for r in records]
    out: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "counts": {"records": len(records), "predictions": sum(r.id in predictions for r in records),
                   "by_task": {t: sum(r.task == t for r in records) for t in sorted({r.task for r in records})},
                   "by_source": {s: sum(r.source == s for r in records) for s in sorted({r.source for r in records})}},
        "label": _by_source(label_items),
    }
    if truth is not None:
        _check_truth(records, truth)
        truth_items = [(r, truth[r.id], parsed[r.id]) for r in records if r.id in truth]
        out["counts"]["with_truth"] = len(truth_items)
        out["truth"] = _by_source(truth_items) if truth_items else {}
    return out
