"""Distances between two samples of one statistic.

Numeric: Wasserstein-1 (`scipy.stats.wasserstein_distance`, in the statistic's unit) and the two-sample
Kolmogorov-Smirnov statistic and p-value (`scipy.stats.ks_2samp`). Categorical (unordered classes): the class
fractions of each side and their total variation distance 0.5 * sum |p - q|.
The ranking distance `gap` is unitless in [0, 1] so that statistics of different units can be ranked together:
the KS statistic for numeric statistics, the total variation distance for categorical ones.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.stats import ks_2samp, wasserstein_distance

from star_vlm.compare.catalogue import Statistic

NAN = float("nan")


def summary(values: np.ndarray) -> dict[str, float]:
    """count, mean, std, median, p05, p95 of (N,) numbers (NaN for N = 0)."""
    if not len(values):
        return {"count": 0, "mean": NAN, "std": NAN, "median": NAN, "p05": NAN, "p95": NAN}
    return {"count": len(values), "mean": float(np.mean(values)), "std": float(np.std(values)),
            "median": float(np.median(values)), "p05": float(np.percentile(values, 5)),
            "p95": float(np.percentile(values, 95))}


def fractions(values: np.ndarray, classes: list[str]) -> dict[str, float]:
    """Fraction of each class among (N,) labels (NaN for N = 0)."""
    n = len(values)
    return {c: (float(np.sum(values == c)) / n if n else NAN) for c in classes}


def numeric_distance(sim: np.ndarray, real: np.ndarray) -> dict[str, float]:
    """w1 (unit of the samples), ks statistic, ks p-value; NaN where a side is empty."""
    if not len(sim) or not len(real):
        return {"w1": NAN, "ks": NAN, "ks_pvalue": NAN}
    ks = ks_2samp(sim, real)
    return {"w1": float(wasserstein_distance(sim, real)), "ks": float(ks.statistic), "ks_pvalue": float(ks.pvalue)}


def total_variation(p: dict[str, float], q: dict[str, float]) -> float:
    if any(math.isnan(v) for v in (*p.values(), *q.values())):
        return NAN
    return 0.5 * sum(abs(p[c] - q[c]) for c in p)


def compare_statistic(stat: Statistic, sim: np.ndarray, real: np.ndarray) -> dict:
    """The comparison record of one statistic: per-side summaries and the distances, with units."""
    if stat.kind == "numeric":
        d = numeric_distance(sim, real)
        return {"kind": "numeric", "unit": stat.unit, "sample": stat.sample,
                "sim": summary(sim), "real": summary(real),
                f"w1_{_unit_tag(stat.unit)}": d["w1"], "ks_statistic": d["ks"], "ks_pvalue": d["ks_pvalue"],
                "mean_difference_sim_minus_real": summary(sim)["mean"] - summary(real)["mean"],
                "gap": d["ks"], "gap_measure": "ks_statistic"}
    classes = sorted(set(sim.tolist()) | set(real.tolist()))
    p, q = fractions(sim, classes), fractions(real, classes)
    sides = {"sim": {"count": len(sim), "fractions": p}, "real": {"count": len(real), "fractions": q}}
    if classes and all(c.lstrip("-").isdigit() for c in classes):  # class codes such as dyn_prop: their mean too
        for side, values in (("sim", sim), ("real", real)):
            sides[side]["mean_code"] = float(np.mean(values.astype(int))) if len(values) else NAN
    return {"kind": "categorical", "unit": "fraction", "sample": stat.sample, **sides,
            "total_variation_fraction": total_variation(p, q), "gap": total_variation(p, q),
            "gap_measure": "total_variation_fraction"}


def _unit_tag(unit: str) -> str:
    """Unit as a name suffix: 'm/s' -> 'mps', 'deg/s' -> 'degps'."""
    return unit.replace("/s", "ps").replace("/", "_per_")


def w1_key(stat: Statistic) -> str:
    """Name of the W1 field of a numeric statistic's record, e.g. 'w1_mps'."""
    return f"w1_{_unit_tag(stat.unit)}"
