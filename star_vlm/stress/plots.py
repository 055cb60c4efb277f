"""Curve plot of a stress sweep (matplotlib, Agg backend; the only module of star_vlm.stress that imports it)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PANELS = (
    ("occlusion filter", ("filter.paper.precision", "filter.paper.recall", "filter.paper.f1"), "fraction"),
    ("label error vs truth", ("radar_labels.radial_velocity_mae_mps", "anno_labels.radial_velocity_mae_mps"), "m/s"),
    ("projection error", ("projection.error_px_median", "projection.error_px_p90",
                            "projection_true_calibration.error_px_median"), "px"),
)


def plot_sweep(result: dict, path: Path) -> str:
    """Three panels against the swept value: filter P/R/F1, label MAEs, projection error."""
    p = result["parameter"]
    x = [row["value"] for row in result["points"]]
    fig, axes = plt.subplots(1, 3, figsize=(12.0, 3.6))
    for ax, (title, names, unit) in zip(axes, PANELS):
        for name in names:
            y = [row["metrics"][name] for row in result["points"]]
            ax.plot(x, [float("nan") if v is None else v for v in y], "o-", ms=4,
                    label=result["metric_names"][name])
        ax.set_xlabel(f"{p['name']} [{p['unit']}]")
        ax.set_ylabel(unit)
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=100, metadata={"Software": None})
    plt.close(fig)
    return path.name
