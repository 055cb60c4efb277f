"""Known-answer cases for the audit's metric functions (hand-computed)."""
import math

import numpy as np
import pytest

from star_vlm.audit.metrics import accuracy, binary_scores, confusion_matrix, distance_stats, error_stats


def test_binary_scores_hand_counts():
    # predicted: T T T F F F T ; truth: T F T T F F F  -> TP 2, FP 2, FN 1, TN 2
    pred = np.array([1, 1, 1, 0, 0, 0, 1], bool)
    truth = np.array([1, 0, 1, 1, 0, 0, 0], bool)
    s = binary_scores(pred, truth)
    assert (s.true_positive, s.false_positive, s.false_negative, s.true_negative) == (2, 2, 1, 2)
    assert s.precision == pytest.approx(2 / 4)
    assert s.recall == pytest.approx(2 / 3)
    assert s.f1 == pytest.approx(2 * 0.5 * (2 / 3) / (0.5 + 2 / 3))  # harmonic mean = 4/7


def test_binary_scores_empty_denominators_are_nan():
    s = binary_scores(np.zeros(3, bool), np.zeros(3, bool))
    assert math.isnan(s.precision) and math.isnan(s.recall) and math.isnan(s.f1)
    assert s.true_negative == 3


def test_binary_scores_shape_mismatch():
    with pytest.raises(ValueError):
        binary_scores(np.zeros(3, bool), np.zeros(4, bool))


def test_confusion_matrix_rows_are_truth():
    truth = np.array([0, 0, 1, 1, 1, 2])
    pred = np.array([0, 1, 1, 1, 0, 0])
    cm = confusion_matrix(truth, pred, 3)
    assert cm.tolist() == [[1, 1, 0], [1, 2, 0], [1, 0, 0]]
    assert accuracy(truth, pred) == pytest.approx(3 / 6)
    with pytest.raises(ValueError):
        confusion_matrix(np.array([3]), np.array([0]), 3)


def test_error_stats_mae_bias():
    # errors: +1, -3, +2, 0 -> MAE 1.5, bias 0, RMSE sqrt(14/4)
    s = error_stats(np.array([2.0, -1.0, 5.0, 4.0]), np.array([1.0, 2.0, 3.0, 4.0]))
    assert s.count == 4
    assert s.mae == pytest.approx(1.5)
    assert s.bias == pytest.approx(0.0)
    assert s.rmse == pytest.approx(math.sqrt(14 / 4))
    assert s.median_abs == pytest.approx(1.5)
    assert math.isnan(error_stats(np.zeros(0), np.zeros(0)).mae)


def test_distance_stats():
    d = distance_stats(np.array([1.0, 2.0, 3.0, 10.0]))
    assert d["count"] == 4 and d["median"] == pytest.approx(2.5) and d["max"] == 10.0
    assert d["mean"] == pytest.approx(4.0)
