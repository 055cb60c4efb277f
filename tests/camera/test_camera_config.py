"""The nuScenes rig file and validation of camera settings."""
from pathlib import Path

import pytest

from simradar.config import load_rig_config
from typedyaml import ConfigError

RIG = Path(__file__).resolve().parents[2] / "configs" / "rig" / "nuscenes.yaml"


def test_nuscenes_rig_has_cam_front_n015_calibration():
    rig = load_rig_config(RIG)
    cam = rig.camera
    assert (cam.width_px, cam.height_px) == (1600, 900)
    assert (cam.fx_px, cam.fy_px, cam.cx_px, cam.cy_px) == (1266.417, 1266.417, 816.267, 491.507)
    assert cam.translation_ego_m == (1.70, 0.016, 1.51)
    assert cam.rate_hz == 12.0
    assert rig.radar.translation_ego_m == (3.412, 0.0, 0.5) and rig.radar.rate_hz == 13.0


def test_unknown_render_key_names_file_key_and_choices(tmp_path):
    bad = tmp_path / "rig.yaml"
    bad.write_text("camera:\n  render:\n    noise_sigma: 3\n")
    with pytest.raises(ConfigError, match=r"rig\.yaml.*camera\.render\.noise_sigma.*noise_sigma_dn"):
        load_rig_config(bad)


@pytest.mark.parametrize("text", ["camera:\n  width_px: 0\n", "camera:\n  render:\n    near_plane_m: -1\n"])
def test_impossible_camera_values_are_rejected(tmp_path, text):
    bad = tmp_path / "rig.yaml"
    bad.write_text(text)
    with pytest.raises(ConfigError, match="rig.yaml"):
        load_rig_config(bad)
