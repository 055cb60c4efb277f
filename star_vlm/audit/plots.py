"""The audit's PNG figures (matplotlib, Agg backend; the only module of star_vlm.audit that imports matplotlib)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DPI = 110


def _save(fig, path: Path) -> str:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    return path.name


def plot_precision_recall(sweep: list[dict[str, float]], paper: tuple[float, float], no_filter: tuple[float, float],
                          paper_setting: str, path: Path) -> str:
    """Recall (x) against precision (y) of the occlusion-filter sweep: one line per tau over N, paper point starred.

    `paper` and `no_filter` are (recall, precision)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    margins = sorted({r["depth_margin_m"] for r in sweep})
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, len(margins)))
    for margin, colour in zip(margins, colours):
        rows = sorted((r for r in sweep if r["depth_margin_m"] == margin), key=lambda r: r["radius_px"])
        ax.plot([r["recall"] for r in rows], [r["precision"] for r in rows], "o-", ms=3, lw=1, color=colour,
                label=f"tau = {margin:g} m")
    ax.plot(*paper, "r*", ms=14, label=f"paper ({paper_setting})")
    ax.plot(*no_filter, "ks", ms=7, label="no filter")
    ax.set_xlabel("recall of truth-visible points")
    ax.set_ylabel("precision (kept points truly visible)")
    ax.set_title("Occlusion filter: N = 5..80 px along each line")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return _save(fig, path)


def plot_projection_errors(errors_px: dict[str, np.ndarray], path: Path) -> str:
    """Histograms of the pixel distance between pipeline and true pixels, total and per cause."""
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    top = max((float(np.percentile(v, 99)) for v in errors_px.values() if len(v)), default=1.0)
    bins = np.linspace(0.0, max(top, 1.0), 50)
    names = {"error": "total", "noise": "measurement noise", "z0": "radar z = 0",
             "time_offset": "object motion (time offset)"}
    for key, values in errors_px.items():
        if len(values):
            ax.hist(np.clip(values, 0, bins[-1]), bins=bins, histtype="step", lw=1.5,
                    label=f"{names.get(key, key)} (median {np.median(values):.1f} px)")
    ax.set_xlabel("pixel distance, pipeline projection vs true scatterer (px, last bin = p99 and above)")
    ax.set_ylabel("radar points")
    ax.set_title("Projection error of radar points in CAM_FRONT")
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_kind_survival(kinds: list[str], projected: list[float], kept: list[float], path: Path) -> str:
    """Bars of projected and filter-kept points per truth kind."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    x = np.arange(len(kinds))
    ax.bar(x - 0.2, projected, 0.4, label="projected")
    ax.bar(x + 0.2, kept, 0.4, label="kept by the occlusion filter")
    ax.set_xticks(x, kinds)
    ax.set_ylabel("radar points")
    ax.set_title("Radar points per truth kind")
    ax.legend(fontsize=8)
    return _save(fig, path)
