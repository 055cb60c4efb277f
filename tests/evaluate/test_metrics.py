import pytest

from star_vlm.errors import StarVLMError
from star_vlm.evaluate.metrics import score
from star_vlm.evaluate.records import QARecord


def rec(i, task, source, label, distance_m=10.0):
    return QARecord(id=f"q{i}", task=task, source=source, split="eval", label=label, question="<image>Q",
                    answer="A", images=("a.jpg",), pixel=(1, 2), distance_m=distance_m)


RECORDS = [
    rec(0, "motion", "radar", "moving"),
    rec(1, "motion", "radar", "static"),
    rec(2, "motion", "anno", "moving"),
    rec(3, "motion", "anno", "static"),
    rec(4, "radial_velocity", "radar", -2.0, distance_m=5.0),
    rec(5, "radial_velocity", "radar", 4.0, distance_m=25.0),
    rec(6, "radial_velocity", "anno", 1.0, distance_m=45.0),
    rec(7, "radial_velocity", "anno", 0.0, distance_m=15.0),
    rec(8, "ego_velocity", "ego", 10.0, distance_m=None),
]
PREDICTIONS = {
    "q0": "The point has motion state moving.",  # right
    "q1": "The point has motion state moving.",  # wrong
    "q2": "I cannot tell.",  # unparseable: wrong, na
    "q3": "static",  # right
    "q4": "The point has radial velocity -1.50 m/s relative to the camera.",  # |err| 0.5
    "q5": "The point has radial velocity 1.00 m/s relative to the camera.",  # |err| 3.0
    "q6": "no idea",  # unparseable
    "q7": "The point has radial velocity \u22120.25 m/s relative to the camera.",  # |err| 0.25
    "q8": "The ego vehicle has velocity 11.00 m/s.",  # |err| 1.0
}


def test_overall_and_per_source():
    m = score(RECORDS, PREDICTIONS)
    motion = m["label"]["all"]["motion"]
    assert motion["accuracy"] == pytest.approx(2 / 4) and motion["na_rate"] == pytest.approx(1 / 4)
    assert m["label"]["radar"]["motion"]["accuracy"] == pytest.approx(1 / 2)
    assert m["label"]["anno"]["motion"]["accuracy"] == pytest.approx(1 / 2)
    assert m["label"]["anno"]["motion"]["na_rate"] == pytest.approx(1 / 2)
    radial = m["label"]["all"]["radial_velocity"]
    assert radial["mae_mps"] == pytest.approx((0.5 + 3.0 + 0.25) / 3)
    assert radial["n"] == 4 and radial["n_parsed"] == 3 and radial["na_rate"] == pytest.approx(0.25)
    assert m["label"]["radar"]["radial_velocity"]["mae_mps"] == pytest.approx(1.75)
    assert m["label"]["anno"]["radial_velocity"]["mae_mps"] == pytest.approx(0.25)
    assert m["label"]["ego"]["ego_velocity"]["mae_mps"] == pytest.approx(1.0)
    assert m["counts"]["records"] == 9 and m["counts"]["by_task"]["motion"] == 4


def test_bins():
    bins = score(RECORDS, PREDICTIONS)["label"]["all"]["radial_velocity"]
    assert bins["by_range_m"]["0-10"] == {"n": 1, "n_parsed": 1, "mae_mps": pytest.approx(0.5)}
    assert bins["by_range_m"]["20-30"]["mae_mps"] == pytest.approx(3.0)
    assert bins["by_range_m"]["30-50"] == {"n": 1, "n_parsed": 0, "mae_mps": None}
    assert bins["by_abs_v_mps"]["0-0.5"]["mae_mps"] == pytest.approx(0.25)  # |v| = 0
    assert bins["by_abs_v_mps"]["2-5"]["n"] == 2  # |v| = 2 and 4


def test_against_truth():
    truth = {"q0": "static", "q1": "moving", "q4": -1.5, "q5": 1.2}  # labels were noisy; q0 wrong, q1 right
    m = score(RECORDS, PREDICTIONS, truth=truth)
    assert m["truth"]["all"]["motion"]["accuracy"] == 0.5 and m["truth"]["all"]["motion"]["n"] == 2
    assert m["truth"]["all"]["radial_velocity"]["mae_mps"] == pytest.approx((0.0 + 0.2) / 2)
    assert m["counts"]["with_truth"] == 4


def test_all_unparseable_gives_none_mae():
    m = score(RECORDS[4:6], {"q4": "?", "q5": "?"})
    assert m["label"]["all"]["radial_velocity"]["mae_mps"] is None
    assert m["label"]["all"]["radial_velocity"]["na_rate"] == 1.0


def test_prediction_ids_must_match():
    with pytest.raises(StarVLMError, match="not in the QA file"):
        score(RECORDS, {**PREDICTIONS, "zzz": "moving"})
    partial = {k: v for k, v in PREDICTIONS.items() if k != "q0"}
    with pytest.raises(StarVLMError, match="have no prediction"):
        score(RECORDS, partial)
    m = score(RECORDS, partial, allow_missing=True)
    assert m["label"]["all"]["motion"]["accuracy"] == pytest.approx(1 / 4)


def test_bad_truth_value():
    with pytest.raises(StarVLMError, match="q0"):
        score(RECORDS, PREDICTIONS, truth={"q0": 3.0})


def test_balanced_accuracy_and_spearman_against_independent_formulas():
    import numpy as np
    from scipy.stats import spearmanr

    from star_vlm.evaluate.metrics import score
    from star_vlm.evaluate.records import QARecord
    from star_vlm.qa.templates import answer

    def rec(i, task, label):
        return QARecord(f"r{i}", task, "radar", "eval", label, "<image>q", "a", ("x.jpg",), (1, 1), 5.0)

    truth = ["static"] * 8 + ["moving"] * 2
    pred = ["static"] * 6 + ["moving"] * 2 + ["moving", "static"]
    records = [rec(i, "motion", t) for i, t in enumerate(truth)]
    m = score(records, {r.id: answer("motion", p) for r, p in zip(records, pred)})["label"]["radar"]["motion"]
    assert m["balanced_accuracy"] == np.mean([6 / 8, 1 / 2]) and m["accuracy"] == 0.7
    values = np.random.default_rng(0).normal(0, 5, 40)
    guesses = np.round(values + np.random.default_rng(1).normal(0, 3, 40), 0)
    records = [rec(i, "radial_velocity", float(v)) for i, v in enumerate(values)]
    m = score(records, {r.id: answer("radial_velocity", g) for r, g in zip(records, guesses)})
    rho = m["label"]["radar"]["radial_velocity"]["spearman"]
    assert abs(rho - spearmanr(values, guesses).statistic) < 1e-12
