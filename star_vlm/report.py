"""OUT/report.md of the main job: the results table in the paper's layout, the audit numbers, and two figures.

matplotlib is imported here only (Agg backend).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping, Sequence

import cv2
import numpy as np

from star_vlm.evaluate.parse import parse_answer
from star_vlm.evaluate.records import QARecord, read_predictions
from star_vlm.jsonio import write_json, write_text_atomic

METHOD_TITLES = {"prior": "Prior (train mean / majority)", "flow": "Optical flow + flat ground (no language)",
                 "tiny_vlm": "Tiny Qwen3-VL, trained here", "oracle": "Oracle (exact truth)"}


def _get(metrics: Mapping[str, Any], *path: str) -> float | None:
    node: Any = metrics
    for key in path:
        if not isinstance(node, Mapping) or key not in node:
            return None
        node = node[key]
    return node if isinstance(node, (int, float)) else None


def _fmt(value: float | None, digits: int) -> str:
    return "N/A" if value is None or not np.isfinite(value) else f"{value:.{digits}f}"


def results_table(metrics: Mapping[str, Mapping[str, Any]]) -> str:
    """Markdown: motion accuracy (anno / radar / truth) and radial-velocity MAE in m/s (anno / radar / truth)."""
    head = ("| Method | Motion acc. anno | Motion acc. radar | Motion acc. truth | Radial MAE anno (m/s) "
            "| Radial MAE radar (m/s) | Radial MAE truth (m/s) | Ego MAE (m/s) | N/A rate |")
    rows = [head, "|" + "---|" * 9]
    for name, m in metrics.items():
        na = [_get(m, "label", "all", t, "na_rate") for t in ("motion", "radial_velocity")]
        na = [v for v in na if v is not None]
        rows.append("| " + " | ".join([
            METHOD_TITLES.get(name, name),
            _fmt(_get(m, "label", "anno", "motion", "accuracy"), 3),
            _fmt(_get(m, "label", "radar", "motion", "accuracy"), 3),
            _fmt(_get(m, "truth", "radar", "motion", "accuracy"), 3),
            _fmt(_get(m, "label", "anno", "radial_velocity", "mae_mps"), 2),
            _fmt(_get(m, "label", "radar", "radial_velocity", "mae_mps"), 2),
            _fmt(_get(m, "truth", "radar", "radial_velocity", "mae_mps"), 2),
            _fmt(_get(m, "label", "ego", "ego_velocity", "mae_mps"), 2),
            _fmt(max(na) if na else None, 3),
        ]) + " |")
    return "\n".join(rows)


def _example_figure(path: Path, record: QARecord, prediction: str, truth: float | str | None) -> None:
    image = cv2.imread(record.images[-1], cv2.IMREAD_COLOR)
    lines = [f"Q: radial velocity at pixel {record.pixel}", f"model: {prediction}",
             f"radar label: {record.label} m/s   truth: {truth if truth is None else round(float(truth), 2)} m/s"]
    banner_h = 16 + 30 * len(lines)
    image[:banner_h] = (0.35 * image[:banner_h]).astype(np.uint8)  # a dark band keeps the text legible
    for i, text in enumerate(lines):
        cv2.putText(image, text, (14, 32 + 30 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (255, 255, 255), 2, cv2.LINE_AA)
    cv2.imwrite(str(path), image)


def _scatter_figure(path: Path, records: Sequence[QARecord], predictions: Mapping[str, Mapping[str, str]],
                    truth: Mapping[str, float | str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    radial = [r for r in records if r.task == "radial_velocity" and r.source == "radar" and r.id in truth]
    true = np.array([float(truth[r.id]) for r in radial])
    fig, axes = plt.subplots(1, len(predictions), figsize=(4 * len(predictions), 4), squeeze=False)
    lim = float(np.nanmax(np.abs(true))) + 2 if len(true) else 10.0
    for ax, (name, preds) in zip(axes[0], predictions.items()):
        pred = np.array([parse_answer("radial_velocity", preds.get(r.id, "")) or np.nan for r in radial], float)
        ax.scatter(true, pred, s=6, alpha=0.5)
        ax.plot([-lim, lim], [-lim, lim], "k--", lw=0.8)
        ax.set(xlim=(-lim, lim), ylim=(-lim, lim), title=METHOD_TITLES.get(name, name),
               xlabel="true radial velocity (m/s, radar frame)", ylabel="predicted (m/s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(out: Path, records: Sequence[QARecord], metrics: Mapping[str, Mapping[str, Any]],
                 audit: Mapping[str, Any], timings: Mapping[str, float], cfg) -> Path:
    """Write OUT/report.md (+ OUT/figures/*.png, OUT/results.json) and return the report path."""
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    truth = json.loads((out / "truth.json").read_text())
    predictions = {name: read_predictions(out / "eval" / name / "predictions.jsonl") for name in metrics}
    example = next((r for r in records if r.task == "radial_velocity" and r.source == "radar"
                    and r.id in predictions.get("tiny_vlm", {})), None)
    if example is not None:
        _example_figure(figures / "example.png", example, predictions["tiny_vlm"][example.id], truth.get(example.id))
    _scatter_figure(figures / "radial_velocity_scatter.png", records,
                    {k: v for k, v in predictions.items() if k != "oracle"}, truth)
    a = audit.get("metrics", {})
    counts = metrics["prior"]["counts"]
    text = f"""# STAR-VLM main job on simulated data

Simulated with `{cfg.sim.config}` ({cfg.sim.scenes} scenes x {cfg.sim.scene_seconds:g} s, seed {cfg.sim.seed});
STAR-Bench from `{cfg.bench.config}`; tiny Qwen3-VL from `{cfg.train.config}`. Evaluation on the held-out
scenes: {counts['records']} QA records ({', '.join(f'{k} {v}' for k, v in counts['by_task'].items())}), at most
{cfg.eval.max_records_per_group} per source and task, drawn with seed {cfg.eval.seed} (`bench/qa_eval_subset.jsonl`).

## Results (held-out sim scenes)

"anno" and "radar" score against the STAR-Bench labels of that source, as the paper does; "truth" scores the
radar queries against the simulator's exact truth. Radial velocity in m/s (MAE), motion state as accuracy.

{results_table(metrics)}

![predicted vs true radial velocity](figures/radial_velocity_scatter.png)

![a query with the model's answer](figures/example.png)

## How right are the labels? (audit against truth, all scenes)

| Quantity | Value |
|---|---|
| Occlusion filter at N = 30 px, tau = 0.3 m: precision / recall / F1 | {_fmt(a.get('filter.paper.precision'), 3)} / {_fmt(a.get('filter.paper.recall'), 3)} / {_fmt(a.get('filter.paper.f1'), 3)} |
| No filter: precision / recall / F1 | {_fmt(a.get('filter.none.precision'), 3)} / {_fmt(a.get('filter.none.recall'), 3)} / {_fmt(a.get('filter.none.f1'), 3)} |
| Best swept filter: N (px), tau (m), F1 | {_fmt(a.get('filter.best.radius_px'), 0)}, {_fmt(a.get('filter.best.depth_margin_m'), 2)}, {_fmt(a.get('filter.best.f1'), 3)} |
| Under-body returns surviving the filter | {_fmt(a.get('filter.kind.underbody.survival_fraction'), 3)} |
| Ghosts surviving the filter | {_fmt(a.get('filter.kind.ghost.survival_fraction'), 3)} |
| Radar motion label accuracy vs truth | {_fmt(a.get('radar_labels.motion.accuracy'), 3)} |
| Radar radial-velocity label MAE vs truth (m/s) = noise floor of the metric | {_fmt(a.get('radar_labels.oracle_floor_mae_mps'), 3)} |
| Anno radial-velocity label MAE vs truth (m/s) | {_fmt(a.get('anno_labels.radial_velocity_mae_mps'), 3)} |
| Projection error, median / p90 (px) | {_fmt(a.get('projection.error_px_median'), 1)} / {_fmt(a.get('projection.error_px_p90'), 1)} |

Full numbers: `audit/audit.json` and the plots in `audit/`.

## Time per step (s)

{chr(10).join(f'- {k}: {v:.1f}' for k, v in timings.items())}
"""
    write_json(out / "results.json", {"metrics": metrics, "timings_s": dict(timings)})
    path = out / "report.md"
    return write_text_atomic(path, text)
