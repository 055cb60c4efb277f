"""Pure metric functions of the audits: binary detection scores, confusion matrices, error statistics.

Conventions: a prediction and its truth are (N,) arrays; an empty denominator gives NaN (never a silent 0), and
the caller decides how to report it. Errors are `prediction - truth` (bias > 0: the prediction is too high).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BinaryScores:
    """Scores of a boolean prediction against a boolean truth (positive class = True)."""

    true_positive: int
    false_positive: int
    false_negative: int
    true_negative: int

    @property
    def precision(self) -> float:
        return _ratio(self.true_positive, self.true_positive + self.false_positive)

    @property
    def recall(self) -> float:
        return _ratio(self.true_positive, self.true_positive + self.false_negative)

    @property
    def f1(self) -> float:
        return _ratio(2 * self.true_positive, 2 * self.true_positive + self.false_positive + self.false_negative)

    def as_dict(self) -> dict[str, float | int]:
        return {"precision": self.precision, "recall": self.recall, "f1": self.f1,
                "true_positive_count": self.true_positive, "false_positive_count": self.false_positive,
                "false_negative_count": self.false_negative, "true_negative_count": self.true_negative}


def _ratio(num: float, den: float) -> float:
    return float(num) / float(den) if den else float("nan")


def binary_scores(predicted: np.ndarray, truth: np.ndarray) -> BinaryScores:
    """Counts of predicted (N,) bool against truth (N,) bool."""
    p, t = np.asarray(predicted, dtype=bool), np.asarray(truth, dtype=bool)
    if p.shape != t.shape or p.ndim != 1:
        raise ValueError(f"binary_scores: prediction {p.shape} and truth {t.shape} must be equal (N,) shapes")
    return BinaryScores(int(np.sum(p & t)), int(np.sum(p & ~t)), int(np.sum(~p & t)), int(np.sum(~p & ~t)))


def confusion_matrix(truth: np.ndarray, predicted: np.ndarray, n_classes: int) -> np.ndarray:
    """(n_classes, n_classes) int64 counts; row = truth class, column = predicted class (codes 0..n-1)."""
    t, p = np.asarray(truth, dtype=np.int64), np.asarray(predicted, dtype=np.int64)
    if t.shape != p.shape or t.ndim != 1:
        raise ValueError(f"confusion_matrix: truth {t.shape} and prediction {p.shape} must be equal (N,) shapes")
    if len(t) and (min(t.min(), p.min()) < 0 or max(t.max(), p.max()) >= n_classes):
        raise ValueError(f"confusion_matrix: class codes must be in 0..{n_classes - 1}")
    return np.bincount(t * n_classes + p, minlength=n_classes * n_classes).reshape(n_classes, n_classes)


def accuracy(truth: np.ndarray, predicted: np.ndarray) -> float:
    """Fraction of equal entries; NaN for no entries."""
    t, p = np.asarray(truth), np.asarray(predicted)
    return _ratio(int(np.sum(t == p)), len(t))


@dataclass(frozen=True)
class ErrorStats:
    """Statistics of errors e = prediction - truth, in the unit of the inputs."""

    count: int
    mae: float  # mean |e|
    bias: float  # mean e
    rmse: float
    median_abs: float
    p90_abs: float


def error_stats(predicted: np.ndarray, truth: np.ndarray) -> ErrorStats:
    """ErrorStats of (N,) predictions against (N,) truth; NaN statistics for N = 0."""
    p, t = np.asarray(predicted, dtype=float), np.asarray(truth, dtype=float)
    if p.shape != t.shape or p.ndim != 1:
        raise ValueError(f"error_stats: prediction {p.shape} and truth {t.shape} must be equal (N,) shapes")
    if not len(p):
        nan = float("nan")
        return ErrorStats(0, nan, nan, nan, nan, nan)
    err = p - t
    abs_err = np.abs(err)
    return ErrorStats(len(err), float(abs_err.mean()), float(err.mean()), float(np.sqrt(np.mean(err**2))),
                      float(np.median(abs_err)), float(np.percentile(abs_err, 90)))


def distance_stats(distance: np.ndarray) -> dict[str, float]:
    """count, mean, median, p90, max of (N,) non-negative distances (e.g. pixel errors); NaN where N = 0."""
    d = np.asarray(distance, dtype=float)
    if not len(d):
        nan = float("nan")
        return {"count": 0, "mean": nan, "median": nan, "p90": nan, "max": nan}
    return {"count": len(d), "mean": float(d.mean()), "median": float(np.median(d)),
            "p90": float(np.percentile(d, 90)), "max": float(d.max())}
