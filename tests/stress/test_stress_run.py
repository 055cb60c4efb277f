"""`star-vlm stress` end to end on 1 scene x 2 s with 2 points per sweep, and its bad-input errors."""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import yaml

from star_vlm.cli import main
from star_vlm.stress.config import load_stress_config
from typedyaml import ConfigError


SIM_CONFIG = Path(__file__).resolve().parents[2] / "configs" / "sim" / "highway.yaml"


def _config(tmp_path, parameter: str, values: list[float]) -> str:
    path = tmp_path / f"{parameter}.yaml"
    path.write_text(yaml.safe_dump({"parameter": parameter, "values": values, "sim_config": str(SIM_CONFIG),
                                    "scenes": 1, "scene_seconds": 2.0, "seed": 7, "workers": 2}))
    return str(path)


def test_extrinsic_yaw_sweep_reuses_scenes_and_moves_pixels_by_fx_delta(tmp_path):
    out = tmp_path / "out"
    assert main(["stress", "--config", _config(tmp_path, "extrinsic_yaw_error_deg", [0.0, 2.0]), "--out", str(out),
                 "--no-progress"]) == 0
    result = json.loads((out / "stress.json").read_text())
    rows = result["points"]
    assert [r["value"] for r in rows] == [0.0, 2.0]
    assert len({r["dataroot"] for r in rows}) == 1  # pipeline side: one generated dataset
    m0, m2 = rows[0]["metrics"], rows[1]["metrics"]
    for name in ("filter.paper.f1", "filter.paper.precision", "filter.paper.recall"):
        assert 0.0 < m0[name] <= 1.0 and 0.0 < m2[name] <= 1.0
    growth = m2["projection_true_calibration.error_px_median"] - m0["projection_true_calibration.error_px_median"]
    # A yaw delta about the radar moves a point at range r by r delta; the camera sees it at depth ~ r + 1.7 m (it sits
    # 1.7 m behind the radar), so each shift is fx delta r / (r + 1.7) <= fx delta (~44 px), >= 0.65 fx delta from
    # r = 3.2 m on: the median lies between (near clutter returns pull it below fx delta).
    fx_delta = 1266.417 * math.radians(2.0)
    assert 0.65 * fx_delta < growth <= 1.05 * fx_delta
    assert (out / "stress.md").is_file() and (out / "extrinsic_yaw_error_deg.png").is_file()
    assert "| 2.000 |" in (out / "stress.md").read_text()


def test_velocity_noise_sweep_regenerates_and_label_error_grows(tmp_path):
    out = tmp_path / "out"
    assert main(["stress", "--config", _config(tmp_path, "radar_velocity_noise_mps", [0.05, 0.6]), "--out", str(out),
                 "--no-progress"]) == 0
    rows = json.loads((out / "stress.json").read_text())["points"]
    assert len({r["dataroot"] for r in rows}) == 2  # data side: one dataset per point
    low, high = (r["metrics"]["radar_labels.radial_velocity_mae_mps"] for r in rows)
    # MAE of quantised N(0, 0.6) noise ~ 0.6 * sqrt(2 / pi) = 0.48 m/s; at 0.05 m/s it is the quantisation's.
    assert low < 0.15 and 0.3 < high < 0.65


def test_unknown_parameter_is_a_config_error_naming_it(tmp_path, capsys):
    path = _config(tmp_path, "warp_factor", [1.0, 2.0])
    with pytest.raises(ConfigError, match="warp_factor.*valid: .*extrinsic_yaw_error_deg"):
        load_stress_config(path)
    assert main(["stress", "--config", path, "--out", str(tmp_path / "o")]) == 2
    assert "warp_factor" in capsys.readouterr().err


def test_shipped_stress_configs_load():
    configs = sorted((Path(__file__).resolve().parents[2] / "configs" / "stress").glob("*.yaml"))
    assert len(configs) >= 9
    names = {load_stress_config(p)[1].name for p in configs}
    assert {"extrinsic_yaw_error_deg", "time_offset_ms", "radar_velocity_noise_mps", "f_norm_px"} <= names
