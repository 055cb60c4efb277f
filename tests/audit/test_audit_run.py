"""`star-vlm audit` end to end on the session's tiny simulated dataset, and its bad-input errors."""
import json
import math

import cv2
import numpy as np
import pytest

from star_vlm.audit.run import run_audit
from star_vlm.audit.truth import truth_for_qa_records
from star_vlm.cli import main
from star_vlm.errors import StarVLMError

REQUIRED = (
    "dataset.keyframes_audited_count", "filter.paper.precision", "filter.paper.recall", "filter.paper.f1",
    "filter.none.precision", "filter.best.f1", "filter.kind.vehicle.projected_count",
    "filter.kind.vehicle.survival_fraction", "filter.kind.scenery.projected_count", "filter.kind.ghost.kept_count",
    "filter.kind.underbody.kept_count", "radar_labels.radial_velocity_mae_mps", "radar_labels.radial_velocity_bias_mps",
    "radar_labels.oracle_floor_mae_mps", "radar_labels.motion.accuracy",
    "radar_labels.motion.confusion.truth_moving.label_moving_count", "anno_labels.radial_velocity_mae_mps",
    "anno_labels.radial_velocity_bias_mps", "anno_labels.box_velocity_only.radial_velocity_mae_mps",
    "anno_labels.motion.accuracy", "ego_labels.speed_mae_mps", "projection.error_px_median",
    "projection.z0_px_median", "projection.noise_px_median", "projection.time_offset_px_median",
)


@pytest.fixture(scope="module")
def audit_out(sim_dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("audit") / "out"
    assert main(["audit", str(sim_dataset), "--version", "v1.0-sim", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def report(audit_out):
    return json.loads((audit_out / "audit.json").read_text())


def test_audit_json_has_every_number_finite(report):
    metrics = report["metrics"]
    for key in REQUIRED:
        assert key in metrics, key
        assert metrics[key] is not None and math.isfinite(metrics[key]), (key, metrics[key])
    assert all(v is None or math.isfinite(v) for v in metrics.values())
    assert report["version"] == "v1.0-sim" and report["star_vlm_version"]
    assert report["config"]["filter"]["paper"]["radius_px"] == 30.0


def test_filter_paper_point_is_in_the_sweep(report):
    m = report["metrics"]
    assert 0.0 < m["filter.paper.f1"] <= 1.0
    paper = [r for r in report["filter_sweep"] if r["radius_px"] == 30.0 and r["depth_margin_m"] == 0.3]
    assert len(paper) == 1 and paper[0]["f1"] == pytest.approx(m["filter.paper.f1"])
    radii = {r["radius_px"] for r in report["filter_sweep"]}
    margins = {r["depth_margin_m"] for r in report["filter_sweep"]}
    assert min(radii) == 5.0 and max(radii) == 80.0 and min(margins) == 0.05 and max(margins) == 3.0
    assert m["filter.best.f1"] >= m["filter.paper.f1"]


def test_label_noise_floor_is_positive(report):
    assert report["metrics"]["radar_labels.oracle_floor_mae_mps"] > 0.0  # the radar's velocity noise


def test_plots_are_pngs(audit_out, report):
    assert len(report["plots"]) == 3
    for name in report["plots"]:
        image = cv2.imread(str(audit_out / name))
        assert image is not None and image.shape[0] > 100, name


def test_truth_for_records_of_the_bench(sim_dataset, tmp_path):
    from star_vlm.config import BenchConfig
    from star_vlm.evaluate.records import read_qa
    from star_vlm.qa.build import build_bench

    cfg = BenchConfig.model_validate({"frames": {"count": 1}})
    build_bench(sim_dataset, "v1.0-sim", tmp_path / "bench", cfg, limit=2, progress=False)
    records = [json.loads(line) for name in ("qa_radar", "qa_anno", "qa_ego")
               for line in (tmp_path / "bench" / f"{name}.jsonl").read_text().splitlines()]
    truth = truth_for_qa_records(sim_dataset, "v1.0-sim", records)
    assert set(truth) == {r["id"] for r in records}
    agree, diffs = [], {"radar": [], "anno": [], "ego": []}
    for r in records:
        value = truth[r["id"]]
        if r["task"] == "motion":
            assert value in ("moving", "static")
            agree.append(value == r["label"])
        else:
            diffs[r["source"]].append(abs(value - r["label_value"]))
    assert agree and sum(agree) / len(agree) > 0.8
    # radar: noise + 0.25 m/s steps; anno: finite-difference box velocities err by up to ~1 m/s for braking cars.
    for source, (median_mps, max_mps) in {"radar": (0.3, 1.0), "anno": (0.3, 3.0), "ego": (0.1, 0.3)}.items():
        assert diffs[source], source
        assert np.median(diffs[source]) < median_mps and max(diffs[source]) < max_mps, (source, diffs[source])
    assert len(read_qa(tmp_path / "bench" / "qa_ego.jsonl")) == 2


def test_every_registered_filter_is_scored_on_the_same_points(report):
    from star_vlm.filters import FILTERS

    m = report["metrics"]
    assert report["filters_scored"] == list(FILTERS) and report["filter_name"] == "paper"
    for name in FILTERS:
        assert 0.0 <= m[f"filter.{name}.precision"] <= 1.0, name
        assert m[f"filter.{name}.true_positive_count"] + m[f"filter.{name}.false_negative_count"] == \
            m["filter.oracle.true_positive_count"], name  # the same visible points for every filter
    for key in ("precision", "recall", "f1", "qa_records_not_visible_fraction"):
        assert m[f"filter.configured.{key}"] == m[f"filter.paper.{key}"]
    assert m["filter.none.recall"] == 1.0 and m["filter.oracle.f1"] == 1.0


def test_audit_refuses_a_non_empty_out_without_overwrite(sim_dataset, audit_out, capsys):
    before = (audit_out / "audit.json").stat().st_mtime_ns
    assert main(["audit", str(sim_dataset), "--out", str(audit_out), "--filters", "paper"]) == 2
    assert "not empty" in capsys.readouterr().err and (audit_out / "audit.json").stat().st_mtime_ns == before
    assert main(["audit", str(sim_dataset), "--out", str(audit_out), "--filters", "paper,boxes", "--overwrite"]) == 0
    assert json.loads((audit_out / "audit.json").read_text())["filters_scored"] == ["paper", "boxes"]


def test_unknown_filter_in_the_list_exits_2(sim_dataset, tmp_path, capsys):
    assert main(["audit", str(sim_dataset), "--out", str(tmp_path / "o"), "--filters", "paper,nearest3"]) == 2
    assert "'nearest3' unknown; valid:" in capsys.readouterr().err


def test_dataroot_without_truth_names_the_path(tmp_path):
    (tmp_path / "v1.0-sim").mkdir()
    with pytest.raises(StarVLMError, match=str(tmp_path / "truth")):
        run_audit(tmp_path, "v1.0-sim", tmp_path / "out")


def test_cli_bad_input_exits_2(tmp_path, capsys):
    assert main(["audit", str(tmp_path), "--out", str(tmp_path / "out")]) == 2
    assert "truth folder not found" in capsys.readouterr().err
