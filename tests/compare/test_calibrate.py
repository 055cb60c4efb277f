"""`simradar calibrate` recovers radar parameters planted in the "real" side of a comparison."""
from __future__ import annotations

import json

import pytest
import yaml

from simradar.cli import main as simradar_main
from star_vlm.cli import main as star_main

from compare_data import generate_tiny  # noqa: E402

PLANTED_NOISE_MPS = 0.3


def _target(tmp_path, planted_noise: float, extra: tuple[str, ...] = (), seconds: float = 1.5) -> str:
    real = generate_tiny(tmp_path / "real", planted_noise, seed=7, seconds=seconds, extra=extra)
    start = generate_tiny(tmp_path / "start", 0.05, seed=7, seconds=seconds)  # the default rig's noise
    out = tmp_path / "target"
    assert star_main(["compare", "--sim", str(start), "--real", str(real), "--real-version", "v1.0-sim",
                      "--out", str(out), "--no-plots", "--no-progress"]) == 0
    return str(out / "compare.json")


def test_one_parameter_is_recovered(tmp_path):
    target = _target(tmp_path, PLANTED_NOISE_MPS)
    rig = tmp_path / "rig.yaml"
    code = simradar_main(["calibrate", "--target", target, "--params", "velocity_noise_mps", "--out", str(rig),
                          "--work", str(tmp_path / "work"), "--budget", "5", "--grid-points", "3",
                          "--bounds", "velocity_noise_mps=0.05:0.65", "--scenes", "1", "--seconds", "1.5",
                          "--seed", "7"])
    assert code == 0
    fitted = yaml.safe_load(rig.read_text())["radar"]["velocity_noise_mps"]
    history = json.loads((tmp_path / "work" / "calibration.json").read_text())["history"]
    assert len(history) <= 5
    start = min(h["objective"] for h in history if h["values"]["velocity_noise_mps"] == 0.05)
    assert abs(fitted - PLANTED_NOISE_MPS) < 0.06, fitted  # the start (0.05) is 0.25 away
    assert min(h["objective"] for h in history) < 0.5 * start


@pytest.mark.slow
def test_two_parameters_are_recovered(tmp_path):
    # The second parameter sets a per-point field's share directly: clean stationary clusters reported as
    # candidates (dyn_prop 3 instead of 1). A planted false-alarm rate of 10 per sweep was not recovered at this size
    # with today's radar (calibrate returned 0, although 8.5 of the 10 per sweep survive the 125-cluster cap).
    target = _target(tmp_path, PLANTED_NOISE_MPS, extra=("rig.radar.stationary_candidate_probability=0.6",),
                     seconds=4.0)
    rig = tmp_path / "rig.yaml"
    code = simradar_main(["calibrate", "--target", target, "--params",
                          "velocity_noise_mps,stationary_candidate_probability", "--out", str(rig), "--work",
                          str(tmp_path / "work"), "--budget", "16", "--grid-points", "3",
                          "--bounds", "velocity_noise_mps=0.05:0.65", "--bounds",
                          "stationary_candidate_probability=0:1", "--scenes", "1", "--seconds", "4.0", "--seed", "7"])
    assert code == 0
    radar = yaml.safe_load(rig.read_text())["radar"]  # start: 0.05 m/s and 0.2
    assert abs(radar["velocity_noise_mps"] - PLANTED_NOISE_MPS) < 0.12, radar["velocity_noise_mps"]
    assert abs(radar["stationary_candidate_probability"] - 0.6) < 0.15, radar["stationary_candidate_probability"]


def test_bad_calibration_input_exits_2(tmp_path, capsys):
    base = ["--out", str(tmp_path / "r.yaml"), "--work", str(tmp_path / "w")]
    assert simradar_main(["calibrate", "--target", str(tmp_path / "none.json"), "--params", "velocity_noise_mps",
                          *base]) == 2
    assert "not found" in capsys.readouterr().err
    (tmp_path / "c.json").write_text("{}")
    assert simradar_main(["calibrate", "--target", str(tmp_path / "c.json"), "--params", "warp_speed", *base]) == 2
    err = capsys.readouterr().err
    assert "warp_speed" in err and "velocity_noise_mps" in err


def test_raw_stands_for_the_radar_file_statistics():
    """simradar cannot import star_vlm: its copy of the radar-file statistic names must equal the catalogue's."""
    from simradar.calibrate import RAW_FILE_STATISTICS, expand_statistics
    from star_vlm.compare.catalogue import RAW_FILE_STATISTICS as CATALOGUE_RAW

    assert RAW_FILE_STATISTICS == CATALOGUE_RAW
    assert expand_statistics(("radar.range_m", "raw", "radar.raw.pdh0")) == ("radar.range_m", *CATALOGUE_RAW)
