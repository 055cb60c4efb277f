"""Bad input to `simradar generate`: one line on stderr, exit code 2, no traceback, nothing written."""
from __future__ import annotations

from pathlib import Path

import pytest

from simradar.cli import main
from simradar.errors import SimulationInputError
from simradar.export.dataset import InstanceRegistry
from simradar.traffic.simulation import TrafficSimulation


@pytest.fixture
def config_file(tmp_path) -> Path:
    path = tmp_path / "sim.yaml"
    path.write_text("seed: 1\nscenes: 1\nscene_seconds: 1.0\n")
    return path


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--set", "export.bogus=1"], "bogus"),
        (["--set", "rig.radar.rate_hz=-13"], "rate_hz"),
        (["--set", "rig.camera.width_px=0"], "width_px"),
        (["--seconds", "-1"], "scene_seconds"),
        (["--set", "export.keyframe_rate_hz=50"], "keyframe_rate_hz"),
        (["--set", "export.camera_frames=some"], "camera_frames"),
        (["--seconds", "2", "--set", "rig.radar.rate_hz=1"], "keyframe_rate_hz"),  # 1 sweep/s for 2 keyframes/s
    ],
)
def test_bad_values_exit_2_and_write_nothing(tmp_path, config_file, capsys, extra, needle):
    out = tmp_path / "out"
    assert main(["generate", "--config", str(config_file), "--out", str(out), "--no-progress", *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "Traceback" not in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_unknown_key_in_the_file_is_named(tmp_path, capsys):
    path = tmp_path / "sim.yaml"
    path.write_text("seed: 1\nexport:\n  jpeg_qualty: 80\n")
    assert main(["generate", "--config", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "jpeg_qualty" in err and str(path) in err and "jpeg_quality" in err  # names the valid keys
    assert not (tmp_path / "o").exists()


def test_missing_config_file(tmp_path, capsys):
    assert main(["generate", "--config", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "o")]) == 2
    assert "not found" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_occupied_out_dir_without_flags(tmp_path, config_file, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    before = sorted(out.rglob("*"))
    assert main(["generate", "--config", str(config_file), "--out", str(out)]) == 2
    assert "--resume or --overwrite" in capsys.readouterr().err
    # --overwrite refuses to delete a folder that is not a simradar dataset; --resume cannot resume it.
    assert main(["generate", "--config", str(config_file), "--out", str(out), "--overwrite"]) == 2
    assert main(["generate", "--config", str(config_file), "--out", str(out), "--resume"]) == 2
    assert sorted(out.rglob("*")) == before and (out / "keep.txt").read_text() == "mine"


def test_resume_and_overwrite_exclude_each_other(tmp_path, config_file, capsys):
    assert main(["generate", "--config", str(config_file), "--out", str(tmp_path / "o"), "--resume", "--overwrite"]) == 2
    assert "not allowed with" in capsys.readouterr().err


def _failing_snapshot(error: Exception):
    def snapshot(self, timestamp_us):
        raise error

    return snapshot


def test_input_error_deep_in_the_simulation_is_one_line(tmp_path, config_file, capsys, monkeypatch):
    monkeypatch.setattr(TrafficSimulation, "snapshot",
                        _failing_snapshot(SimulationInputError("traffic.lanes: cannot place\nthe ego")))
    assert main(["generate", "--config", str(config_file), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "simradar generate: error: traffic.lanes: cannot place the ego"


@pytest.mark.parametrize("bug", [ValueError("plain ValueError"), KeyError("k"), RuntimeError("r")])
def test_genuine_bugs_keep_their_traceback(tmp_path, config_file, monkeypatch, bug):
    monkeypatch.setattr(TrafficSimulation, "snapshot", _failing_snapshot(bug))
    with pytest.raises(type(bug)):
        main(["generate", "--config", str(config_file), "--out", str(tmp_path / "o"), "--no-progress"])


def test_instance_limit_is_an_input_error():
    registry = InstanceRegistry()
    registry.extend([f"scenery/{i}" for i in range(65535)])  # uint16 max: the last index a map can hold
    assert registry.index_of("scenery/65534") == 65535
    with pytest.raises(SimulationInputError, match="65535 instances"):
        registry.index_of("one-more")
