"""OUT/report.md of a comparison: the ranked table, one figure per statistic with its numbers, the two sides' frames
side by side (a loose-pcd real side shows the first CAM_FRONT image found in its folder, without radar points)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from star_vlm.compare.catalogue import STATISTICS
from star_vlm.compare.distances import w1_key
from star_vlm.compare.samples import DatasetSamples, FrameView

REPORT_FILE = "report.md"
FIGURES_DIR = "figures"


def _f(value, digits: int = 3) -> str:
    return "n/a" if value is None else f"{value:.{digits}g}" if abs(value) >= 1e4 else f"{value:.{digits}f}"


def _ref_text(refs: list[dict]) -> str:
    return "; ".join(f"{r['quantity']} {r['value']:g} {r['unit']} ({r['source']}; {r['match']})" for r in refs)


def _numeric_lines(rec: dict, unit: str, w1: str) -> list[str]:
    lines = ["| | count | mean | std | median | p05 | p95 |", "|---|---|---|---|---|---|---|"]
    for side in ("sim", "real"):
        s = rec[side]
        lines.append(f"| {side} | {s['count']} | {_f(s['mean'])} | {_f(s['std'])} | {_f(s['median'])} | "
                     f"{_f(s['p05'])} | {_f(s['p95'])} |")
    lines.append("")
    lines.append(f"W1 = {_f(rec[w1])} {unit}, KS = {_f(rec['ks_statistic'])} (p = {_f(rec['ks_pvalue'])})")
    return lines


def _categorical_lines(rec: dict) -> list[str]:
    classes = list(rec["sim"]["fractions"])
    lines = ["| class | sim | real |", "|---|---|---|"]
    lines += [f"| {c} | {_f(rec['sim']['fractions'][c])} | {_f(rec['real']['fractions'][c])} |" for c in classes]
    lines.append("")
    extra = ""
    if "mean_code" in rec["sim"]:
        extra = f"; mean code sim {_f(rec['sim']['mean_code'])}, real {_f(rec['real']['mean_code'])}"
    lines.append(f"total variation = {_f(rec['total_variation_fraction'])} (n sim {rec['sim']['count']}, "
                 f"real {rec['real']['count']}){extra}")
    return lines


def _frame_figure(view: FrameView | None, side: str, out: Path) -> str | None:
    from star_vlm.compare.plots import plot_frame

    if view is None:
        return None
    return plot_frame(view, f"{side}: {Path(view.image_path).name} ({len(view.kept)} radar points in image, "
                            f"{int(np.sum(view.kept))} kept)", out / FIGURES_DIR / f"frame_{side}.png")


def write_report(result: dict, sim: DatasetSamples, real_samples: dict[str, np.ndarray], real_frame: FrameView | None,
                 out: Path) -> dict:
    """Write the figures and report.md; return their file names (relative to OUT)."""
    from star_vlm.compare.plots import plot_statistic

    labels = (f"sim ({result['sim']['version']})", f"real ({result['real'].get('version', 'samples')})")
    figures = {}
    for stat in STATISTICS:
        rec = result["statistics"][stat.name]
        title = f"{stat.name}: gap {_f(rec['gap'])} ({rec['gap_measure']})"
        name = plot_statistic(stat, sim.samples[stat.name], real_samples[stat.name], labels,
                              rec.get("nuscenes_reference", []), title, out / FIGURES_DIR / f"{stat.name}.png")
        figures[stat.name] = f"{FIGURES_DIR}/{name}"
    frames = {side: _frame_figure(view, side, out) for side, view in (("sim", sim.frame), ("real", real_frame))}
    lines = [
        "# Sim-to-real comparison", "",
        f"- sim: `{result['sim']['dataroot']}` version `{result['sim']['version']}`, "
        f"{result['sim']['keyframes_used']} keyframes",
        f"- real: `{result['real'].get('dataroot', result['real'].get('samples_file'))}` version "
        f"`{result['real'].get('version', 'n/a')}`, {result['real'].get('keyframes_used', 'n/a')} keyframes",
        f"- star_vlm {result['star_vlm_version']}, schema {result['schema_version']}; numbers in `compare.json`", "",
        "## Ranking (largest gap first)", "",
        "gap: KS statistic (numeric) or total variation distance (categorical), unitless in [0, 1].", "",
        "| rank | statistic | gap | measure | W1 |", "|---|---|---|---|---|",
    ]
    for row in result["ranking"]:
        stat = next(s for s in STATISTICS if s.name == row["statistic"])
        w1 = f"{_f(row[w1_key(stat)])} {stat.unit}" if stat.kind == "numeric" else "-"
        lines.append(f"| {row['rank']} | {row['statistic']} | {_f(row['gap'])} | {row['gap_measure']} | {w1} |")
    lines += ["", "## Frames", "", "| sim | real |", "|---|---|",
              "| " + " | ".join(f"![{side} frame]({FIGURES_DIR}/{name})" if name else f"({side}: no frame, samples "
                                f"file only)" for side, name in frames.items()) + " |", ""]
    group = None
    for stat in STATISTICS:
        rec = result["statistics"][stat.name]
        if stat.group != group:
            group = stat.group
            lines += [f"## {group}", ""]
        lines += [f"### {stat.name}", "", f"One sample: {stat.sample}.", "", f"![{stat.name}]({figures[stat.name]})", ""]
        lines += _numeric_lines(rec, stat.unit, w1_key(stat)) if stat.kind == "numeric" else _categorical_lines(rec)
        if rec.get("nuscenes_reference"):
            lines += ["", f"nuScenes reference: {_ref_text(rec['nuscenes_reference'])}"]
        lines.append("")
    (out / REPORT_FILE).write_text("\n".join(lines) + "\n", encoding="utf-8")
    return {"markdown": REPORT_FILE, "figures": figures, "frames": {k: v and f"{FIGURES_DIR}/{v}"
                                                                    for k, v in frames.items()}}
