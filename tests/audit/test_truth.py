"""Truth readers and `truth_for_qa_records` on hand-built files with closed-form answers; bad files fail clearly."""
import json
import math

import cv2
import numpy as np
import pytest

from star_vlm.audit import truth as T
from star_vlm.errors import StarVLMError
import audit_hand_truth as hand_truth


@pytest.fixture()
def root(tmp_path):
    return hand_truth.build(tmp_path / "data")


def test_truth_for_qa_records_closed_form(root):
    out = T.truth_for_qa_records(root, hand_truth.VERSION, hand_truth.records())
    assert out["r/1/rv"] == pytest.approx(-4.5)
    assert out["r/2/m"] == "static" and out["r/1/m"] == "moving"
    assert out["a/m"] == "moving"
    assert out["e"] == pytest.approx(10.0)
    # camera at (1.7, 0, 1.5); query point (21.7, 5, 0.3): ray (20, 5, -1.2).
    # camera velocity = (10, 0, 0) + (0, 0, 0.1) x (1.7, 0, 1.5) = (10, 0.17, 0); box - camera = (-5, -0.17, 0).
    expected = (-5.0 * 20.0 - 0.17 * 5.0) / math.sqrt(20.0**2 + 5.0**2 + 1.2**2)
    assert out["a/rv"] == pytest.approx(expected, abs=1e-9)


def test_query_height_moves_the_query_point(root):
    out = T.truth_for_qa_records(root, hand_truth.VERSION, hand_truth.records(), query_height_m=1.5)
    expected = (-5.0 * 20.0 - 0.17 * 5.0) / math.sqrt(20.0**2 + 5.0**2)  # query at camera height
    assert out["a/rv"] == pytest.approx(expected, abs=1e-9)


def test_read_radar_truth_fields(root):
    truth = T.read_radar_truth(root / "truth/RADAR_FRONT/log__RADAR_FRONT__1000.npz")
    assert len(truth) == 3 and truth.camera_token == "cam-sd"
    assert truth.position_radar_m.shape == (3, 3) and truth.kind.dtype == np.uint8


def test_missing_truth_folder_names_the_path(tmp_path):
    (tmp_path / hand_truth.VERSION).mkdir()
    with pytest.raises(StarVLMError, match=str(tmp_path / "truth")):
        T.truth_for_qa_records(tmp_path, hand_truth.VERSION, hand_truth.records())


@pytest.mark.parametrize("field", ["visible", "camera_token", "kind"])
def test_radar_truth_missing_field(root, field):
    path = root / "truth/RADAR_FRONT/log__RADAR_FRONT__1000.npz"
    arrays = hand_truth.radar_truth_arrays()
    del arrays[field]
    np.savez(path, **arrays)
    with pytest.raises(StarVLMError, match=f"'{field}' missing"):
        T.read_radar_truth(path)


def test_radar_truth_length_mismatch_and_bad_kind(root):
    path = root / "truth/RADAR_FRONT/log__RADAR_FRONT__1000.npz"
    arrays = hand_truth.radar_truth_arrays()
    arrays["moving"] = arrays["moving"][:2]
    np.savez(path, **arrays)
    with pytest.raises(StarVLMError, match="'moving' has 2 rows"):
        T.read_radar_truth(path)
    arrays = hand_truth.radar_truth_arrays()
    arrays["kind"] = np.array([0, 1, 9], dtype=np.uint8)
    np.savez(path, **arrays)
    with pytest.raises(StarVLMError, match="'kind' has value 9"):
        T.read_radar_truth(path)


def test_radar_truth_not_an_npz(root):
    path = root / "truth/RADAR_FRONT/log__RADAR_FRONT__1000.npz"
    path.write_bytes(b"not a zip")
    with pytest.raises(StarVLMError, match="not a readable .npz"):
        T.read_radar_truth(path)


def test_point_index_out_of_range(root):
    bad = [dict(hand_truth.records()[0], point_index=7)]
    with pytest.raises(StarVLMError, match="point_index 7"):
        T.truth_for_qa_records(root, hand_truth.VERSION, bad)


def test_ego_motion_malformed(root):
    path = root / "truth" / hand_truth.VERSION / "ego_motion.json"
    path.write_text(json.dumps([{"sample_data_token": "cam-sd", "timestamp": 1000, "velocity_ego_mps": [1, 2],
                                 "speed_mps": 1.0, "yaw_rate_radps": 0.0}]))
    with pytest.raises(StarVLMError, match="'velocity_ego_mps' must be 3 finite numbers"):
        T.read_ego_motion(root, hand_truth.VERSION)
    path.write_text("[{")
    with pytest.raises(StarVLMError, match="not valid JSON"):
        T.read_ego_motion(root, hand_truth.VERSION)


def test_annotation_motion_missing_field(root):
    path = root / "truth" / hand_truth.VERSION / "annotation_motion.json"
    path.write_text(json.dumps([{"sample_annotation_token": "ann-a", "velocity_global_mps": [0, 0, 0],
                                 "yaw_rate_radps": 0.0}]))
    with pytest.raises(StarVLMError, match="annotation_motion.json: record 0: field 'moving' missing"):
        T.read_annotation_motion(root, hand_truth.VERSION)


def test_depth_and_instance_png(root):
    depth = np.array([[0, 256 * 10], [512, 65535]], dtype=np.uint16)
    cv2.imwrite(str(root / "truth/CAM_FRONT_x_depth.png"), depth)  # wrong place: not found
    folder = root / "truth" / "CAM_FRONT"
    folder.mkdir()
    cv2.imwrite(str(folder / "f_depth.png"), depth)
    cv2.imwrite(str(folder / "f_instance.png"), np.array([[0, 1], [2, 0]], dtype=np.uint16))
    d = T.read_depth_m(root, "CAM_FRONT", "samples/CAM_FRONT/f.jpg")
    assert d[0, 0] == 0.0 and d[0, 1] == pytest.approx(10.0) and d[1, 0] == pytest.approx(2.0)
    inst = T.read_instance_map(root, "CAM_FRONT", "samples/CAM_FRONT/f.jpg")
    names = T.read_instances(root)
    assert names[inst[1, 0] - 1] == "scenery/guardrail-0" and names[inst[0, 1] - 1] == "inst-a"
    cv2.imwrite(str(folder / "g_depth.png"), np.zeros((2, 2), np.uint8))
    with pytest.raises(StarVLMError, match="g_depth.png: depth truth must be a single-channel uint16"):
        T.read_depth_m(root, "CAM_FRONT", "g.jpg")
    with pytest.raises(StarVLMError, match="h_depth.png: depth truth image not found"):
        T.read_depth_m(root, "CAM_FRONT", "h.jpg")
