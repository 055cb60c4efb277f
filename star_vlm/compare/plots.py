"""Figures of the comparison report (matplotlib, Agg backend; the only module of star_vlm.compare that imports it)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from star_vlm.compare.catalogue import Statistic  # noqa: E402
from star_vlm.compare.samples import FrameView  # noqa: E402

DPI = 100
COLOURS = {"sim": "tab:blue", "real": "tab:orange"}


def _save(fig, path: Path) -> str:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    return path.name


def plot_statistic(stat: Statistic, sim: np.ndarray, real: np.ndarray, labels: tuple[str, str],
                   references: list[dict], title: str, path: Path) -> str:
    """Overlaid density histograms (numeric) or side-by-side class fractions (categorical) of both datasets."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    if stat.kind == "numeric":
        pooled = np.concatenate([sim, real])
        if len(pooled):
            lo, hi = np.percentile(pooled, [0.5, 99.5])
            if hi <= lo:
                lo, hi = lo - 0.5, hi + 0.5
            bins = np.linspace(lo, hi, 41)
            for side, values, name in (("sim", sim, labels[0]), ("real", real, labels[1])):
                if len(values):
                    ax.hist(np.clip(values, lo, hi), bins=bins, density=True, histtype="stepfilled", alpha=0.35,
                            color=COLOURS[side], edgecolor=COLOURS[side], label=f"{name} (n={len(values)})")
        for ref in references:
            if ref["quantity"] == "mean":
                ax.axvline(ref["value"], color="k", ls="--", lw=1, label=f"nuScenes ref. mean {ref['value']:g}")
        ax.set_xlabel(f"{stat.name} [{stat.unit}]")
        ax.set_ylabel("density")
    else:
        classes = sorted(set(sim.tolist()) | set(real.tolist()))
        x = np.arange(len(classes))
        for k, (side, values, name) in enumerate((("sim", sim, labels[0]), ("real", real, labels[1]))):
            frac = [float(np.mean(values == c)) if len(values) else 0.0 for c in classes]
            ax.bar(x + (k - 0.5) * 0.4, frac, width=0.4, color=COLOURS[side], alpha=0.7,
                   label=f"{name} (n={len(values)})")
        for ref in references:
            if ref["quantity"].startswith("fraction:") and ref["quantity"][9:] in classes:
                i = classes.index(ref["quantity"][9:])
                ax.hlines(ref["value"], i - 0.45, i + 0.45, colors="k", linestyles="--", lw=1)
        ax.set_xticks(x, classes, rotation=30 if len(classes) > 4 else 0, ha="right" if len(classes) > 4 else "center",
                      fontsize=7 if len(classes) > 6 else 9)
        ax.set_ylabel("fraction")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    return _save(fig, path)


def plot_frame(view: FrameView, title: str, path: Path) -> str:
    """The keyframe image with its projected radar points coloured by depth (hollow: removed by the occlusion filter)."""
    image = plt.imread(view.image_path)
    fig, ax = plt.subplots(figsize=(8.0, 4.5))
    ax.imshow(image)
    if len(view.depth_m):
        vmax = float(np.percentile(view.depth_m, 95))
        kept = view.kept
        sc = ax.scatter(view.uv_px[kept, 0], view.uv_px[kept, 1], c=view.depth_m[kept], cmap="turbo", vmin=0,
                        vmax=vmax, s=14, edgecolors="k", linewidths=0.3)
        ax.scatter(view.uv_px[~kept, 0], view.uv_px[~kept, 1], facecolors="none", edgecolors="w", s=14,
                   linewidths=0.8)
        fig.colorbar(sc, ax=ax, fraction=0.03, label="depth [m]")
    ax.set_xlim(0, image.shape[1])
    ax.set_ylim(image.shape[0], 0)
    ax.set_axis_off()
    ax.set_title(title, fontsize=9)
    return _save(fig, path)
