"""The audit's PNG figures (matplotlib, Agg backend; the only module of star_vlm.audit that imports matplotlib)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
import numpy as np  # noqa: E402

DPI = 110


def _save(fig, path: Path) -> str:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    return path.name


def plot_precision_recall(sweep: list[dict[str, float]], filters: dict[str, tuple[float, float]], paper_setting: str,
                          path: Path) -> str:
    """Recall (x) against precision (y): the paper rule's N x tau sweep (one line per tau over N) and one marker per
    scored filter; `filters` maps a name to its (recall, precision)."""
    fig, ax = plt.subplots(figsize=(7.2, 5.4))
    margins = sorted({r["depth_margin_m"] for r in sweep})
    colours = plt.cm.Greys(np.linspace(0.35, 0.8, len(margins)))
    for margin, colour in zip(margins, colours):
        rows = sorted((r for r in sweep if r["depth_margin_m"] == margin), key=lambda r: r["radius_px"])
        ax.plot([r["recall"] for r in rows], [r["precision"] for r in rows], "-", lw=0.8, color=colour,
                label=f"paper sweep, tau = {margin:g} m" if margin in (margins[0], margins[-1]) else None)
    markers = "*os^vDPX<>hp"
    colours = plt.cm.tab10(np.linspace(0.0, 1.0, 10))
    for i, (name, (recall, precision)) in enumerate(filters.items()):
        ax.plot(recall, precision, markers[i % len(markers)], ms=10 if i == 0 else 8, color=colours[i % 10],
                label=name + (f" ({paper_setting})" if name == "paper" else ""))
    ax.set_xlabel("recall of truth-visible points")
    ax.set_ylabel("precision (kept points truly visible)")
    ax.set_title("Radar occlusion filters against exact visibility")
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


def plot_filter_kinds(kinds: list[str], survival: dict[str, list[float]], path: Path) -> str:
    """Grouped bars: the fraction of each truth kind's points that each filter keeps."""
    fig, ax = plt.subplots(figsize=(8.0, 4.2))
    x = np.arange(len(kinds))
    width = 0.8 / max(len(survival), 1)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    bars, faces, handles = [], [], []  # every bar in one collection: one artist to build and draw, not one per bar
    for i, (name, values) in enumerate(survival.items()):
        colour = colours[i % len(colours)]
        for left, top in zip(x - 0.4 + i * width, np.nan_to_num(values)):
            bars.append([(left, 0.0), (left, top), (left + width, top), (left + width, 0.0)])
            faces.append(colour)
        handles.append(Patch(facecolor=colour, label=name))
    ax.add_collection(PolyCollection(bars, facecolors=faces, edgecolors="none"))
    ax.set_xlim(-0.6, len(kinds) - 0.4)
    ax.set_xticks(x, kinds)
    ax.set_ylabel("fraction kept")
    ax.set_ylim(0, 1.05)
    ax.set_title("Survival per truth kind (visible: vehicle, scenery; never visible: clutter, ghost, under-body)")
    ax.legend(handles=handles, fontsize=7, ncol=5, loc="upper center", bbox_to_anchor=(0.5, -0.08))  # below the
    return _save(fig, path)  # axes: never over a bar, and no search for the emptiest corner (loc="best") to pay
