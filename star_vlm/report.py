"""OUT/report.md of the main job: the goal table against truth per domain, the goal verdicts, the paper-layout
table against labels, the audit numbers per domain, the loss curve, scatter panels, every run's timings and load.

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
from star_vlm.qa.frames import keyframe_rgb

METHOD_TITLES = {"prior": "Prior (train median / majority)", "flow": "Optical flow + flat ground (no language)",
                 "tiny_vlm": "Tiny Qwen3-VL, trained here", "oracle": "Oracle (exact truth)"}
NA_RATE = ("N/A rate: the share of questions whose answer could not be parsed (no motion word, no number); such an "
           "answer counts as wrong for accuracy and is left out of the MAE. The table shows the largest N/A rate "
           "over the motion and radial-velocity questions of that method.")
FILTER_NOTE = ("\"No filter\" keeps every projected radar point; \"best swept filter\" is the best F1 of the paper's "
               "nearest-neighbour rule over the swept N (px) and tau (m). Both are F1 of \"kept\" against \"truly "
               "visible\": when few projected points are occluded, dropping any point costs more recall than it "
               "gains precision, so keeping every point can score a higher F1 than every setting of the rule. "
               "F1 weighs both errors alike; the labels only care about precision (a kept occluded point is a "
               "wrong label, a dropped visible one is merely a missing question).")


def _get(metrics: Mapping[str, Any], *path: str) -> float | None:
    node: Any = metrics
    for key in path:
        if not isinstance(node, Mapping) or key not in node:
            return None
        node = node[key]
    return node if isinstance(node, (int, float)) else None


def _fmt(value: float | None, digits: int) -> str:
    return "N/A" if value is None or not np.isfinite(value) else f"{value:.{digits}f}"


# (column title, path in metrics.json, digits)
GOAL_COLUMNS = (
    ("Motion acc. radar (truth)", ("truth", "radar", "motion", "accuracy"), 3),
    ("Motion bal. acc. radar (truth)", ("truth", "radar", "motion", "balanced_accuracy"), 3),
    ("Radial MAE radar (truth, m/s)", ("truth", "radar", "radial_velocity", "mae_mps"), 2),
    ("Spearman radar", ("truth", "radar", "radial_velocity", "spearman"), 2),
    ("Radial MAE anno (truth, m/s)", ("truth", "anno", "radial_velocity", "mae_mps"), 2),
    ("Spearman anno", ("truth", "anno", "radial_velocity", "spearman"), 2),
    ("Ego MAE (truth, m/s)", ("truth", "ego", "ego_velocity", "mae_mps"), 2),
)
PAPER_COLUMNS = (
    ("Motion acc. anno", ("label", "anno", "motion", "accuracy"), 3),
    ("Motion acc. radar", ("label", "radar", "motion", "accuracy"), 3),
    ("Radial MAE anno (m/s)", ("label", "anno", "radial_velocity", "mae_mps"), 2),
    ("Radial MAE radar (m/s)", ("label", "radar", "radial_velocity", "mae_mps"), 2),
    ("Ego MAE (m/s)", ("label", "ego", "ego_velocity", "mae_mps"), 2),
)


def _na_rate(m: Mapping[str, Any]) -> float | None:
    na = [_get(m, "label", "all", t, "na_rate") for t in ("motion", "radial_velocity")]
    na = [v for v in na if v is not None]
    return max(na) if na else None


def table(metrics: Mapping[str, Mapping[str, Any]], columns=GOAL_COLUMNS) -> str:
    """Markdown table, one row per method, the given columns plus the N/A rate."""
    head = "| Method | " + " | ".join(c[0] for c in columns) + " | N/A rate |"
    rows = [head, "|" + "---|" * (len(columns) + 2)]
    for name, m in metrics.items():
        cells = [_fmt(_get(m, *path), digits) for _, path, digits in columns]
        rows.append("| " + " | ".join([METHOD_TITLES.get(name, name), *cells, _fmt(_na_rate(m), 3)]) + " |")
    return "\n".join(rows)


def results_table(metrics: Mapping[str, Mapping[str, Any]]) -> str:
    """The paper's layout: motion accuracy and radial / ego MAE against the STAR-Bench labels."""
    return table(metrics, PAPER_COLUMNS)


def goal_verdicts(model: Mapping[str, Any], prior: Mapping[str, Any]) -> list[tuple[str, bool | None, str]]:
    """(goal, met, numbers) for each goal of the main job; met is None where a number is missing."""
    def value(m, *path):
        return _get(m, "truth", *path)

    out = []
    acc, bal, prior_acc = (value(model, "radar", "motion", "accuracy"),
                           value(model, "radar", "motion", "balanced_accuracy"),
                           value(prior, "radar", "motion", "accuracy"))
    ok = None if None in (acc, bal, prior_acc) else bal >= 0.8 and acc > prior_acc
    out.append(("radar motion: balanced accuracy >= 0.80 and accuracy above the majority prior", ok,
                f"balanced {_fmt(bal, 3)}, accuracy {_fmt(acc, 3)} vs prior {_fmt(prior_acc, 3)}"))
    for source in ("radar", "anno"):
        mae, rho = value(model, source, "radial_velocity", "mae_mps"), value(model, source, "radial_velocity", "spearman")
        prior_mae = value(prior, source, "radial_velocity", "mae_mps")
        ok = None if None in (mae, rho, prior_mae) else mae <= 0.6 * prior_mae and rho >= 0.5
        out.append((f"{source} radial velocity: MAE <= 0.6 x prior and Spearman >= 0.5", ok,
                    f"MAE {_fmt(mae, 2)} vs 0.6 x {_fmt(prior_mae, 2)} = {_fmt(None if prior_mae is None else 0.6 * prior_mae, 2)}"
                    f" m/s, Spearman {_fmt(rho, 2)}"))
    mae, prior_mae = value(model, "ego", "ego_velocity", "mae_mps"), value(prior, "ego", "ego_velocity", "mae_mps")
    ok = None if None in (mae, prior_mae) else mae <= 0.6 * prior_mae
    out.append(("ego velocity: MAE <= 0.6 x prior", ok,
                f"MAE {_fmt(mae, 2)} vs 0.6 x {_fmt(prior_mae, 2)} = {_fmt(None if prior_mae is None else 0.6 * prior_mae, 2)} m/s"))
    return out


def _example_figure(path: Path, record: QARecord, prediction: str, truth: float | str | None) -> None:
    image = np.ascontiguousarray(keyframe_rgb(record)[..., ::-1])  # BGR; the arrow drawn if not materialized
    lines = [f"Q: radial velocity at pixel {record.pixel}", f"model: {prediction}",
             f"radar label: {record.label} m/s   truth: {truth if truth is None else round(float(truth), 2)} m/s"]
    banner_h = 16 + 30 * len(lines)
    image[:banner_h] = (0.35 * image[:banner_h]).astype(np.uint8)  # a dark band keeps the text legible
    for i, text in enumerate(lines):
        cv2.putText(image, text, (14, 32 + 30 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (255, 255, 255), 2, cv2.LINE_AA)
    cv2.imwrite(str(path), image)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _scatter_figure(path: Path, records: Sequence[QARecord], predictions: Mapping[str, Mapping[str, str]],
                    truth: Mapping[str, float | str]) -> None:
    """Predicted against true radial velocity, one panel per (method, source), with n and MAE in the title."""
    plt = _plt()
    sources = ("radar", "anno")
    fig, axes = plt.subplots(len(sources), len(predictions), figsize=(4 * len(predictions), 4 * len(sources)),
                             squeeze=False)
    for row, source in enumerate(sources):
        radial = [r for r in records if r.task == "radial_velocity" and r.source == source and r.id in truth]
        true = np.array([float(truth[r.id]) for r in radial])
        lim = float(np.nanmax(np.abs(true))) + 2 if len(true) else 10.0
        for ax, (name, preds) in zip(axes[row], predictions.items()):
            parsed = [parse_answer("radial_velocity", preds.get(r.id, "")) for r in radial]
            pred = np.array([np.nan if v is None else v for v in parsed], float)
            ok = ~np.isnan(pred)
            mae = float(np.abs(pred[ok] - true[ok]).mean()) if ok.any() else float("nan")
            ax.scatter(true, pred, s=6, alpha=0.5)
            ax.plot([-lim, lim], [-lim, lim], "k--", lw=0.8)
            ax.set(xlim=(-lim, lim), ylim=(-lim, lim), xlabel=f"true radial velocity, {source} queries (m/s)",
                   ylabel="predicted (m/s)",
                   title=f"{METHOD_TITLES.get(name, name)}\n{source}: n = {len(true)}, MAE = {mae:.2f} m/s")
            ax.title.set_fontsize(9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _loss_figure(path: Path, log_path: Path) -> bool:
    """Training loss (answer tokens, mean cross-entropy) against the optimizer step; False without a log."""
    if not log_path.is_file():
        return False
    rows = [json.loads(line) for line in log_path.read_text().splitlines() if line.strip()]
    if not rows:
        return False
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot([r["step"] for r in rows], [r["loss"] for r in rows], lw=1)
    ax.set(xlabel="optimizer step", ylabel="answer-token cross-entropy", yscale="log", title="training loss")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def _audit_table(audits: Mapping[str, Mapping[str, Any]]) -> str:
    names = list(audits)
    rows = ["| Quantity | " + " | ".join(names) + " |", "|" + "---|" * (len(names) + 1)]

    def row(title: str, *keys_digits: tuple[str, int]) -> None:
        cells = [" / ".join(_fmt(audits[n].get("metrics", {}).get(k), d) for k, d in keys_digits) for n in names]
        rows.append(f"| {title} | " + " | ".join(cells) + " |")

    row("Paper filter (N = 30 px, tau = 0.3 m): precision / recall / F1",
        ("filter.paper.precision", 3), ("filter.paper.recall", 3), ("filter.paper.f1", 3))
    row("No filter: precision / recall / F1", ("filter.none.precision", 3), ("filter.none.recall", 3),
        ("filter.none.f1", 3))
    row("Best swept filter: N (px), tau (m), F1", ("filter.best.radius_px", 0), ("filter.best.depth_margin_m", 2),
        ("filter.best.f1", 3))
    row("Under-body returns surviving the paper filter", ("filter.paper.kind.underbody.survival_fraction", 3))
    row("Ghosts surviving the paper filter", ("filter.paper.kind.ghost.survival_fraction", 3))
    row("Radar motion label accuracy vs truth", ("radar_labels.motion.accuracy", 3))
    row("Radar radial-velocity label MAE vs truth (m/s) = noise floor", ("radar_labels.oracle_floor_mae_mps", 3))
    row("Anno radial-velocity label MAE vs truth (m/s)", ("anno_labels.radial_velocity_mae_mps", 3))
    row("Projection error, median / p90 (px)", ("projection.error_px_median", 1), ("projection.error_px_p90", 1))
    return "\n".join(rows)


def _runs_section(runs: Sequence[Mapping[str, Any]]) -> str:
    lines = []
    for i, run in enumerate(runs, start=1):
        t = run.get("timings_s", {})
        load = run.get("load_avg_1_5_15_start"), run.get("load_avg_1_5_15_end")
        lines.append(f"- run {i} (started {run.get('started_utc')}, training {run.get('training')}): total "
                     f"{run.get('total_s', 0) / 60:.1f} min; load average (1/5/15 min) at start {load[0]}, at end "
                     f"{load[1]} on {run.get('cpu_count')} CPUs; steps (s): "
                     + ", ".join(f"{k} {v:.1f}" for k, v in t.items()))
    return "\n".join(lines)


def _conclusion(verdicts, model: Mapping[str, Any], prior: Mapping[str, Any], runs) -> str:
    met = [g for g, ok, _ in verdicts if ok]
    missed = [(g, numbers) for g, ok, numbers in verdicts if not ok]
    total_min = runs[-1].get("total_s", 0) / 60 if runs else float("nan")
    load = runs[-1].get("load_avg_1_5_15_end") if runs else None
    text = (f"The tiny Qwen3-VL trained here meets {len(met)} of {len(verdicts)} goals against the simulator's truth "
            f"on the held-out scenes. ")
    if missed:
        text += "Not met: " + "; ".join(f"{g} ({n})" for g, n in missed) + ". "
    else:
        text += "Every goal is met. "
    text += (f"This run took {total_min:.1f} min all in, with a 1-minute load average of "
             f"{load[0] if load else 'N/A'} on the machine at its end (a load above the CPU count means other work "
             "shared the cores and the wall time is inflated). The oracle row is the floor that the radar labels' "
             "own noise sets; the prior row is the best constant answer (training median, majority class) of each "
             "source and task.")
    return text


def write_report(out: Path, records: Sequence[QARecord], metrics: Mapping[str, Mapping[str, Any]],
                 by_domain: Mapping[str, Mapping[str, Mapping[str, Any]]], audits: Mapping[str, Mapping[str, Any]],
                 runs: Sequence[Mapping[str, Any]], cfg, train_cfg) -> Path:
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
    has_loss = _loss_figure(figures / "loss.png", Path(train_cfg.output_dir) / "train_log.jsonl")
    verdicts = goal_verdicts(metrics["tiny_vlm"], metrics["prior"])
    counts = metrics["prior"]["counts"]
    sims = "; ".join(f"{s.name}: `{s.config}`, {s.scenes} scenes x {s.scene_seconds:g} s, seed {s.seed}"
                     for s in cfg.sim)
    domain_tables = "\n\n".join(f"**{d}** (held-out {by_domain[d]['prior']['counts']['records']} records)\n\n"
                                f"{table(by_domain[d])}" for d in by_domain)
    verdict_lines = "\n".join(f"- {'met' if ok else 'NOT met' if ok is False else 'N/A'}: {g} ({n})"
                              for g, ok, n in verdicts)
    honest = ("" if all(ok for _, ok, _ in verdicts) else
              "\n**Not every goal is met** by this run; the lines marked NOT met give the measured numbers. ")
    d = train_cfg.data
    text = f"""# STAR-VLM main job on simulated data

Data: {sims}. STAR-Bench from `{cfg.bench.config}` (the pipeline runs once per dataset; the QA writer and the audit
read that one run). Tiny Qwen3-VL from `{cfg.train.config}`: {train_cfg.optim.max_steps} steps of
{train_cfg.optim.batch_size} records, inputs: {d.max_frames} frames at <= {d.max_pixels} px each
{'as the 2 temporal slices of one patch, ' if d.stack_frames else ''}{f'plus {d.marker_crop_px} px crops around the queried pixel, ' if d.marker_crop_px else ''}trained on {', '.join(d.sources)} records.
Evaluation on the held-out scenes: {counts['records']} QA records ({', '.join(f'{k} {v}' for k, v in counts['by_task'].items())}),
at most {cfg.eval.max_records_per_group} per domain, source and task, drawn with seed {cfg.eval.seed}
(`qa_eval_subset.jsonl`).

## Goals (against the simulator's truth, held-out scenes, both domains)

{table(metrics)}

{verdict_lines}
{honest}
{NA_RATE}

## Per domain

{domain_tables}

## Against the STAR-Bench labels (the paper's layout)

"anno" and "radar" score against the labels of that source, as the paper does.

{results_table(metrics)}

![predicted vs true radial velocity](figures/radial_velocity_scatter.png)

{'![training loss](figures/loss.png)' if has_loss else '(no training log: the model was reused)'}

![a query with the model's answer](figures/example.png)

## How right are the labels? (audit against truth, all scenes of each dataset)

{_audit_table(audits)}

{FILTER_NOTE}

Full numbers: `audit/<domain>/audit.json` and the plots there.

## Time and machine load

{_runs_section(runs)}

## Conclusion

{_conclusion(verdicts, metrics['tiny_vlm'], metrics['prior'], runs)}
"""
    write_json(out / "results.json", {"metrics": metrics, "by_domain": by_domain, "runs": list(runs),
                                      "goals": [{"goal": g, "met": ok, "numbers": n} for g, ok, n in verdicts]})
    path = out / "report.md"
    return write_text_atomic(path, text)
