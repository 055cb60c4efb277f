"""The compiled paths of the filters and the lidar reader give the same bits as their numpy / k-d tree references:
`nearby.ball_pairs` (vs `ball_pairs_tree`), `lidar_surface.lidar_ground_xy` (vs `sight.ground_plane_xy` of
`lidar_camera_xyz_m`), `sight.lowest_seen_height_lidar` (vs `lowest_seen_height_lidar_sorted`), and the
memory-mapped `read_lidar_bin` (vs `np.fromfile`); on random data with exact ties and boundary cases."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from star_vlm.data.lidar import LidarBatch, read_lidar_bin
from star_vlm.filters.lidar_surface import lidar_camera_xyz_m, lidar_ground_xy
from star_vlm.filters.nearby import ball_pairs, ball_pairs_tree
from star_vlm.filters.sight import (
    KEYFRAME_SHIFT_M, ground_plane_xy, lowest_seen_height_lidar, lowest_seen_height_lidar_sorted,
)


@pytest.mark.parametrize("p", [2.0, np.inf])
def test_ball_pairs_equal_the_kd_tree_reference_with_points_on_the_radius(p):
    rng = np.random.default_rng(21)
    # integer offsets 3-4-5 and on the axes: exactly at distance 5 (2-norm) or 5 (max norm) from the queries
    queries = np.concatenate([rng.integers(-50, 50, (60, 2)).astype(float), rng.uniform(-50, 50, (300, 2))])
    ring = np.array([[3, 4], [-4, 3], [5, 0], [0, -5], [5, 5], [-5, 2], [5.000000001, 0], [4.999999999, 0]])
    points = np.concatenate([(queries[:60, None, :] + ring[None]).reshape(-1, 2), rng.uniform(-60, 60, (20000, 2)),
                             queries[:5]])  # and points on queries
    for radius in (5.0, np.where(np.arange(len(queries)) % 3 == 0, 5.0, rng.uniform(0.0, 5.0, len(queries)))):
        q, i = ball_pairs(points, queries, radius, p=p)
        q_ref, i_ref = ball_pairs_tree(points, queries, radius, p=p)
        assert len(q) > 2000
        np.testing.assert_array_equal(q, q_ref)
        np.testing.assert_array_equal(i, i_ref)
    on_ring = ball_pairs(points[:len(ring)], queries[:1], 5.0, p=p)[1]  # the first query's ring
    assert on_ring.tolist() == ([0, 1, 2, 3, 7] if p == 2.0 else [0, 1, 2, 3, 4, 5, 7])


def test_ball_pairs_of_nothing_and_of_a_zero_radius():
    points = np.array([[1.0, 2.0], [1.0, 2.0], [3.0, 2.0]])
    assert [a.size for a in ball_pairs(points[:0], points, 1.0)] == [0, 0]
    assert [a.size for a in ball_pairs(points, points[:0], 1.0)] == [0, 0]
    q, i = ball_pairs(points, points[:1], 0.0)
    assert q.tolist() == [0, 0] and i.tolist() == [0, 1]  # only the coincident points
    with pytest.raises(ValueError, match="valid: 2, inf"):
        ball_pairs(points, points, 1.0, p=1.0)


def _random_lidar(rng, keyframes: int, count: int) -> tuple[LidarBatch, np.ndarray, np.ndarray]:
    keyframe = np.sort(rng.integers(0, keyframes, count))
    uv = np.column_stack([rng.uniform(0, 1600, count), rng.uniform(0, 900, count)])
    lidar = LidarBatch(uv, rng.uniform(1.0, 80.0, count), rng.uniform(-0.5, 4.0, count), keyframe,
                       np.ones(keyframes, bool))
    intrinsic = np.tile(np.array([[1266.4, 0.0, 816.3], [0.0, 1266.4, 491.5], [0.0, 0.0, 1.0]]), (keyframes, 1, 1))
    intrinsic[:, 0, 0] += rng.uniform(-20, 20, keyframes)
    camera_from_global = np.tile(np.eye(4), (keyframes, 1, 1))  # tilted, turned cameras: up is not a camera axis
    angles = np.column_stack([np.full(keyframes, -np.pi / 2) + rng.uniform(-0.1, 0.1, keyframes),
                              rng.uniform(-np.pi, np.pi, keyframes), rng.uniform(-0.05, 0.05, keyframes)])
    camera_from_global[:, :3, :3] = Rotation.from_euler("xyz", angles).as_matrix()
    camera_from_global[:, :3, 3] = rng.uniform(-100, 100, (keyframes, 3))
    return lidar, intrinsic, camera_from_global


def test_lidar_ground_xy_is_the_numpy_composition_bit_for_bit():
    rng = np.random.default_rng(22)
    lidar, intrinsic, camera_from_global = _random_lidar(rng, 7, 5000)
    rows = np.flatnonzero(lidar.height_ego_m >= 0.3)
    want = ground_plane_xy(lidar_camera_xyz_m(lidar, intrinsic, rows), lidar.keyframe[rows], camera_from_global)
    got = lidar_ground_xy(lidar, intrinsic, camera_from_global, rows)
    assert got.shape == want.shape and got.tobytes() == want.tobytes()
    assert lidar_ground_xy(lidar, intrinsic, camera_from_global, rows[:0]).shape == (0, 2)


def test_lowest_seen_height_lidar_is_the_sorted_reference_bit_for_bit():
    rng = np.random.default_rng(23)
    keyframes, count = 4, 20000
    keyframe = np.sort(rng.integers(0, keyframes, count))
    xy = rng.uniform(-90, 90, (count, 2))
    xy[1::7] = xy[::7][: len(xy[1::7])]  # exact duplicates: equal distances in one bin
    lidar_xy = np.column_stack([xy[:, 0] + keyframe * KEYFRAME_SHIFT_M, xy[:, 1]])
    height = rng.uniform(0.3, 3.0, count)
    camera_height = rng.uniform(1.0, 2.0, keyframes)
    point_keyframe = np.sort(rng.integers(0, keyframes, 3000))
    point_xy = np.column_stack([rng.uniform(-90, 90, 3000) + point_keyframe * KEYFRAME_SHIFT_M,
                                rng.uniform(-90, 90, 3000)])
    local = lidar_xy[:3000] - np.column_stack([keyframe[:3000] * KEYFRAME_SHIFT_M, np.zeros(3000)])
    nearer = np.hypot(local[:, 0], local[:, 1])  # thresholds exactly at lidar points' distances ...
    nearer[::5] = rng.uniform(-5, 120, len(nearer[::5]))
    nearer[::11] = np.inf  # ... and beyond every point
    for args in ((point_keyframe, point_xy, nearer), (keyframe[:3000], lidar_xy[:3000], nearer)):
        for bin_deg, reach in ((0.2, 80.0), (1.5, 30.0)):
            a = lowest_seen_height_lidar_sorted(*args, keyframe, lidar_xy, height, camera_height, bin_deg, reach, 1.33)
            b = lowest_seen_height_lidar(*args, keyframe, lidar_xy, height, camera_height, bin_deg, reach, 1.33)
            assert np.isfinite(a).sum() > 500 and np.isinf(a).sum() > 50
            assert a.tobytes() == b.tobytes()
    empty = lowest_seen_height_lidar(point_keyframe, point_xy, nearer, keyframe[:0], lidar_xy[:0], height[:0],
                                     camera_height, 0.2, 80.0, 1.33)
    assert np.all(empty == -np.inf)


def test_the_memory_mapped_reader_gives_the_file_rows(tmp_path):
    rows = np.random.default_rng(24).normal(size=(1234, 5)).astype("<f4")
    path = tmp_path / "sweep.pcd.bin"
    rows.tofile(path)
    got = read_lidar_bin(path)
    assert got.dtype == np.dtype("<f4") and got.shape == (1234, 5) and not got.flags.writeable
    assert got.tobytes() == np.fromfile(path, dtype="<f4").tobytes()
    (tmp_path / "empty.pcd.bin").write_bytes(b"")
    assert read_lidar_bin(tmp_path / "empty.pcd.bin").shape == (0, 5)
