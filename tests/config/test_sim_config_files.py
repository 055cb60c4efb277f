"""What a new user meets on the `simradar generate` command line: a scene shorter than one keyframe interval is
refused; a typo is named against the file that holds it (the rig file or the sim YAML); a sim YAML copied away
from its rig file reports the missing rig file and its own typos together. One line, exit 2, nothing written."""
from __future__ import annotations

from pathlib import Path

import pytest

from simradar.cli import main
from simradar.config import DEFAULT_CONFIG, load_sim_config
from typedyaml import ConfigError

RIG = "camera:\n  width_px: 800\n  height_px: 450\n  cx_px: 400.0\n  cy_px: 225.0\n"


def _generate(config: Path, out: Path, *extra: str) -> int:
    return main(["generate", "--config", str(config), "--out", str(out), "--no-progress", *extra])


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    return err


@pytest.fixture
def sim_with_rig(tmp_path) -> tuple[Path, Path]:
    (tmp_path / "rig").mkdir()
    rig = tmp_path / "rig" / "cam.yaml"
    rig.write_text(RIG)
    (tmp_path / "sim").mkdir()
    sim = tmp_path / "sim" / "run.yaml"
    sim.write_text("seed: 1\nscenes: 1\nscene_seconds: 1.0\nrig_file: ../rig/cam.yaml\n")
    return sim, rig


@pytest.mark.parametrize("seconds", ["0.1", "0.49"])
def test_scene_shorter_than_one_keyframe_interval_is_refused(tmp_path, capsys, seconds):
    out = tmp_path / "out"
    assert _generate(DEFAULT_CONFIG, out, "--seconds", seconds) == 2
    err = _one_line_error(capsys)
    assert "scene_seconds" in err and "keyframe" in err and "0.5 s" in err  # 1 / 2 Hz, the default keyframe rate
    assert not out.exists()


def test_one_keyframe_interval_is_enough(sim_with_rig):
    sim, _ = sim_with_rig
    assert load_sim_config(sim, ["scene_seconds=0.5"]).scene_seconds == 0.5


def test_the_keyframe_interval_follows_the_keyframe_rate(sim_with_rig):
    sim, _ = sim_with_rig
    with pytest.raises(ConfigError, match="1 s"):
        load_sim_config(sim, ["scene_seconds=0.9", "export.keyframe_rate_hz=1.0"])


def test_typo_in_the_rig_file_names_the_rig_file(sim_with_rig, tmp_path, capsys):
    sim, rig = sim_with_rig
    rig.write_text(RIG + "  fx_pxx: 600.0\n")
    assert _generate(sim, tmp_path / "out") == 2
    err = _one_line_error(capsys)
    assert f"{rig.resolve()}: unknown key 'camera.fx_pxx'" in err and "fx_px" in err
    assert str(sim) not in err  # the sim YAML holds no fault
    assert not (tmp_path / "out").exists()


def test_typo_in_the_sim_yaml_still_names_the_sim_yaml(sim_with_rig, tmp_path, capsys):
    sim, rig = sim_with_rig
    sim.write_text(sim.read_text() + "export:\n  jpeg_qualty: 80\n")
    assert _generate(sim, tmp_path / "out") == 2
    err = _one_line_error(capsys)
    assert f"{sim}: unknown key 'export.jpeg_qualty'" in err and str(rig.resolve()) not in err


def test_copied_sim_yaml_reports_missing_rig_and_its_own_typo(sim_with_rig, tmp_path, capsys):
    sim, _ = sim_with_rig
    elsewhere = tmp_path / "copies" / "deep"
    elsewhere.mkdir(parents=True)
    copy = elsewhere / "run.yaml"
    copy.write_text(sim.read_text().replace("seed: 1", "sede: 1"))
    assert _generate(copy, tmp_path / "out") == 2
    err = _one_line_error(capsys)
    assert "'rig_file' '../rig/cam.yaml' not found" in err and str(elsewhere.parent / "rig" / "cam.yaml") in err
    assert f"{copy}: unknown key 'sede'" in err
    assert not (tmp_path / "out").exists()


def test_faulty_rig_and_sim_typo_are_both_reported(sim_with_rig, tmp_path, capsys):
    sim, rig = sim_with_rig
    rig.write_text(RIG + "radar:\n  rate_hzz: 13\n")
    sim.write_text(sim.read_text() + "scenez: 3\n")
    assert _generate(sim, tmp_path / "out") == 2
    err = _one_line_error(capsys)
    assert "radar.rate_hzz" in err and str(rig.resolve()) in err and "'scenez'" in err and str(sim) in err


@pytest.mark.parametrize("text", ["- seed: 1\n", "just a string\n"])
def test_top_level_not_a_mapping_is_named(tmp_path, capsys, text):
    path = tmp_path / "sim.yaml"
    path.write_text(text)
    assert _generate(path, tmp_path / "out") == 2
    err = _one_line_error(capsys)
    assert str(path) in err and "mapping" in err


def test_a_radar_cross_check_names_the_rig_file_and_its_fields_in_one_short_line(sim_with_rig, tmp_path, capsys):
    sim, rig = sim_with_rig
    rig.write_text(RIG + "radar:\n  scan_order: [near]\n")  # the default zones have a far and a near scan
    assert _generate(sim, tmp_path / "out") == 2
    err = _one_line_error(capsys)
    assert f"{rig.resolve()}: 'radar':" in err and "scan_order ['near'] must name each scan" in err
    assert len(err) < 300  # the message, not a dump of the whole radar section
