"""`star-vlm compare` finds a planted shift (doubled radar velocity noise) with the expected size; bad input."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from star_vlm.cli import main
from star_vlm.compare.catalogue import BY_NAME, STATISTICS
from star_vlm.compare.distances import compare_statistic, numeric_distance

from compare_data import SIGMA_REAL_MPS, SIGMA_SIM_MPS  # noqa: E402


@pytest.fixture(scope="module")
def result(compare_out):
    return json.loads((compare_out / "compare.json").read_text())


def test_velocity_statistic_ranks_first_with_the_expected_w1(result):
    top = result["ranking"][0]
    assert top["statistic"] in ("radar.radial_velocity_comp_mps", "radar.radial_velocity_mps",
                                "qa.radar.radial_velocity_mps"), result["ranking"][:3]
    comp = result["statistics"]["radar.radial_velocity_comp_mps"]
    # Same seed: every point's noise is n and 2n. Most returns are static (true compensated velocity 0), and the
    # compensated fields are not quantised, so the quantile coupling pairs each point with itself:
    # W1 ~= E|2n - n| = sigma_sim * sqrt(2 / pi).
    expected = (SIGMA_REAL_MPS - SIGMA_SIM_MPS) * math.sqrt(2.0 / math.pi)
    assert 0.75 * expected < comp["w1_mps"] < 1.15 * expected, (comp["w1_mps"], expected)
    # Nothing but velocity-derived statistics moved.
    for name in ("radar.range_m", "radar.azimuth_deg", "radar.rcs_dbsm", "radar.points_filtered_per_keyframe_count",
                 "annotations.distance_m", "ego.speed_mps"):
        assert result["statistics"][name]["gap"] == 0.0, name


def test_every_statistic_is_reported_with_units_and_ranked(result, compare_out):
    assert [r["rank"] for r in result["ranking"]] == list(range(1, len(STATISTICS) + 1))
    gaps = [r["gap"] for r in result["ranking"]]
    assert gaps == sorted(gaps, reverse=True)
    for stat in STATISTICS:
        rec = result["statistics"][stat.name]
        if stat.kind == "numeric":
            assert rec["unit"] == stat.unit and any(k.startswith("w1_") for k in rec) and "ks_statistic" in rec
        else:
            assert 0.0 <= rec["total_variation_fraction"] <= 1.0
    assert result["statistics"]["radar.in_image_depth_m"]["nuscenes_reference"][0]["value"] == 41.9
    report = (compare_out / "report.md").read_text()
    for stat in STATISTICS:
        assert f"figures/{stat.name}.png" in report and (compare_out / "figures" / f"{stat.name}.png").is_file()
    assert (compare_out / "figures" / "frame_sim.png").is_file() and (compare_out / "figures" / "frame_real.png").is_file()


def test_w1_and_ks_against_closed_form():
    rng = np.random.default_rng(0)
    a = rng.normal(0.0, 1.0, 20000)
    d = numeric_distance(a, a + 0.5)  # a shift: W1 = shift exactly, KS = 2 Phi(0.25) - 1 = 0.197
    assert d["w1"] == pytest.approx(0.5, abs=1e-9) and d["ks"] == pytest.approx(0.197, abs=0.01)
    rec = compare_statistic(BY_NAME["radar.dyn_prop"], np.array(["0", "1", "1", "1"]), np.array(["1", "1", "0", "0"]))
    assert rec["total_variation_fraction"] == pytest.approx(0.25) and rec["sim"]["mean_code"] == pytest.approx(0.75)


def test_real_samples_reproduce_the_same_distances(noise_pair, compare_out, result, tmp_path):
    sim, _ = noise_pair
    out = tmp_path / "again"
    assert main(["compare", "--sim", str(sim), "--real-samples", str(compare_out / "samples_real.npz"),
                 "--out", str(out), "--no-plots", "--no-progress"]) == 0
    again = json.loads((out / "compare.json").read_text())
    assert again["statistics"] == result["statistics"]


def test_bad_inputs_exit_2_with_a_clear_message(noise_pair, tmp_path, capsys):
    sim, real = noise_pair
    not_nuscenes = tmp_path / "photos"
    not_nuscenes.mkdir()
    (not_nuscenes / "a.txt").write_text("x")
    assert main(["compare", "--sim", str(sim), "--real", str(not_nuscenes), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "--real" in err and "v1.0-mini" in err and "not found" in err and "Traceback" not in err
    assert main(["compare", "--sim", str(sim), "--real", str(real), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err  # version mismatch: the real root holds v1.0-sim, not the default v1.0-mini
    assert "'v1.0-mini' not found" in err and "v1.0-sim" in err
    assert main(["compare", "--sim", str(sim), "--real", str(sim), "--real-version", "v1.0-sim",
                 "--out", str(tmp_path / "o")]) == 2
    assert "same dataset" in capsys.readouterr().err
