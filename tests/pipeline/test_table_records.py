"""The shortcuts of the fast path against what they replace: token -> record dicts against the devkit's nusc.get,
and the cull of boxes behind the camera against corners computed independently with the devkit's Box."""
import numpy as np
import pytest
from nuscenes.utils.data_classes import Box
from pyquaternion import Quaternion

import tinyroot
from star_vlm.data.tables import open_nuscenes, records_of, token_records, transform_matrix
from star_vlm.errors import StarVLMError
from star_vlm.projection import BOX_NEAR_M, box_corners_m, boxes_behind_camera, project_boxes_batch


def test_token_records_are_the_devkit_records(tiny_root):
    nusc = open_nuscenes(tiny_root, tinyroot.VERSION)
    for table in ("sample_data", "ego_pose", "calibrated_sensor", "sample"):
        rows = getattr(nusc, table)
        by_token = token_records(nusc, table)
        assert len(by_token) == len(rows) > 0
        assert all(by_token[r["token"]] is nusc.get(table, r["token"]) for r in rows)
        assert token_records(nusc, table) is by_token  # built once per NuScenes object
    with pytest.raises(KeyError):
        token_records(nusc, "sample_data")["no-such-token"]


def test_records_of_names_table_and_token(tiny_root):
    nusc = open_nuscenes(tiny_root, tinyroot.VERSION)
    tokens = [r["token"] for r in nusc.ego_pose[:2]]
    assert records_of(nusc, "ego_pose", tokens, "x") == [nusc.get("ego_pose", t) for t in tokens]
    with pytest.raises(StarVLMError, match=r"ego_pose\.json: no record with token 'missing' \(referred to by a test"):
        records_of(nusc, "ego_pose", tokens + ["missing"], "a test")


def _devkit_corner_depths(center, size, rotation_wxyz, camera_from_global) -> np.ndarray:
    """(8,) camera-frame depths of the devkit Box's corners."""
    corners = Box(center, size, Quaternion(rotation_wxyz)).corners()  # (3, 8) global
    return (camera_from_global[:3, :3] @ corners + camera_from_global[:3, 3:4])[2]


def test_boxes_behind_camera_only_flags_boxes_wholly_behind():
    rng = np.random.default_rng(7)
    m = 400
    center = rng.uniform(-30, 30, size=(m, 3))
    size = rng.uniform(0.5, 12.0, size=(m, 3))
    quats = rng.normal(size=(m, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    cams = np.stack([np.linalg.inv(transform_matrix(rng.uniform(-5, 5, 3).tolist(), q.tolist()))
                     for q in rng.normal(size=(m, 4))])
    behind = boxes_behind_camera(center, size, cams)
    depths = np.stack([_devkit_corner_depths(c, s, q, k) for c, s, q, k in zip(center, size, quats, cams)])
    all_behind = (depths <= BOX_NEAR_M).all(axis=1)
    assert 0 < behind.sum() < m  # both kinds occur
    assert not (behind & ~all_behind).any()  # never a box with a corner in front
    assert behind.sum() >= 0.6 * all_behind.sum()  # and most of those wholly behind are found
    rotation = np.stack([Quaternion(q).rotation_matrix for q in quats])
    k = np.tile(np.array([[800.0, 0, 640], [0, 800, 360], [0, 0, 1]]), (m, 1, 1))
    xyxy, valid = project_boxes_batch(box_corners_m(center, size, rotation), cams, k, np.tile([1280.0, 720.0], (m, 1)))
    assert not valid[behind].any() and (xyxy[behind] == 0).all()


def test_boxes_behind_camera_keeps_a_box_across_the_near_plane():
    cam = np.eye(4)  # camera frame = global: depth is z
    center = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, -3.0], [0.0, 0.0, np.nan]])
    size = np.array([[2.0, 2.0, 2.5], [2.0, 2.0, 2.0], [1.0, 1.0, 1.0]])  # half diagonal 2.06 / 1.73 / -
    # box 0 reaches depth 0.25 > 0.1 (z = -1 + 1.25); box 1 ends at z = -2 (bound -3 + 1.73 < 0.1): behind; NaN: kept
    assert boxes_behind_camera(center, size, np.repeat(cam[None], 3, axis=0)).tolist() == [False, True, False]
