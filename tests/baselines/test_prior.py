"""The prior is the best constant per source and task: the training median (velocities), the majority class."""
import numpy as np

from star_vlm.baselines.predict import prior_predictions
from star_vlm.evaluate.parse import parse_answer
from star_vlm.evaluate.records import QARecord


def rec(i, task, source, label, split="train"):
    return QARecord(f"{source}/{task}/{split}/{i}", task, source, split, label, "<image>q", "a", ("x.jpg",),
                    (1, 1), 5.0)


def test_median_and_majority_per_source_and_task():
    radial = [-17.0, -17.0, -16.0, -15.0, 4.0]  # skewed: the mean (-12.2) is not the MAE-optimal constant
    anno = [-1.0, -2.0, -30.0]
    train = ([rec(i, "radial_velocity", "radar", v) for i, v in enumerate(radial)]
             + [rec(i, "radial_velocity", "anno", v) for i, v in enumerate(anno)]
             + [rec(i, "motion", "radar", m) for i, m in enumerate(["static"] * 4 + ["moving"])]
             + [rec(i, "motion", "anno", m) for i, m in enumerate(["moving"] * 3 + ["static"])])
    queries = [rec(0, "radial_velocity", "radar", 0.0, "eval"), rec(0, "radial_velocity", "anno", 0.0, "eval"),
               rec(0, "motion", "radar", "moving", "eval"), rec(0, "motion", "anno", "static", "eval")]
    pred = prior_predictions(train, queries)
    answers = [parse_answer(q.task, pred[q.id]) for q in queries]
    assert answers == [-16.0, -2.0, "static", "moving"]
    # the median's MAE on the training values is the smallest any constant reaches (checked on a grid)
    grid = np.linspace(-20, 5, 2501)
    best = grid[np.argmin([np.abs(np.array(radial) - c).mean() for c in grid])]
    assert abs(best - answers[0]) < 0.02
