"""Rendered depth and instance maps against closed-form geometry, on hand-made snapshots."""
import numpy as np
import pytest

from camera_scenes import boxes, ego, highway, index_of, snapshot
from simradar.camera.config import CameraConfig
from simradar.camera.pinhole import camera_from_global, pixels_to_rays
from simradar.camera.render import CameraFrame, InstanceIndexError, render_frame
from simradar.geometry import project_to_pixels, rotation_z

CAM = CameraConfig()


def render(snap, seed=0, camera=CAM, index=None) -> CameraFrame:
    return render_frame(snap, camera, np.random.default_rng(seed), index or index_of(snap))


def ray_plane_depth(camera: CameraConfig, e, uv, point_global, normal_global) -> float:
    """Depth along the optical axis where the pixel's ray meets a plane: solved in the global frame."""
    to_global = camera_from_global(e, camera).inverse()
    origin = to_global.translation_m
    direction = to_global.rotate(pixels_to_rays(np.array([uv], float), camera.intrinsic))[0]  # camera z = 1
    return float(np.dot(point_global - origin, normal_global) / np.dot(direction, normal_global))


def test_frame_types_and_shapes():
    frame = render(snapshot())
    assert frame.rgb.shape == (900, 1600, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth_m.shape == (900, 1600) and frame.depth_m.dtype == np.float32
    assert frame.instance.shape == (900, 1600) and frame.instance.dtype == np.uint16
    assert frame.timestamp_us == 1_000_000


@pytest.mark.parametrize("yaw_rad, position_m", [(0.0, (0.0, 0.0, 0.0)), (2.3, (300.0, -75.0, 0.0))])
def test_ground_depth_is_flat_ground_closed_form(yaw_rad, position_m):
    frame = render(snapshot(ego_state=ego(yaw_rad, position_m)))
    v = np.arange(CAM.height_px, dtype=float)
    expected = np.where(v > CAM.cy_px, CAM.fy_px * CAM.translation_ego_m[2] / (v - CAM.cy_px), 0.0)
    for u in (0, 400, 816, 1599):
        np.testing.assert_allclose(frame.depth_m[:, u], expected, rtol=2e-6)
    assert np.all(frame.instance == 0)


def test_box_facing_camera_depth_and_instance_extent():
    distance_m = 14.0  # from the camera to the box's rear face, along the optical axis
    length, width, height = 4.0, 2.0, 3.0
    cx_ego = CAM.translation_ego_m[0] + distance_m + length / 2
    snap = snapshot(boxes([dict(id="car", center=(cx_ego, CAM.translation_ego_m[1], height / 2),
                                size=(width, length, height))]))
    frame = render(snap)
    u0, v0 = round(CAM.cx_px), round(CAM.cy_px)
    assert frame.depth_m[v0, u0] == pytest.approx(distance_m, rel=1e-6)
    assert frame.instance[v0, u0] == 1
    # The region of the instance is bounded by the projected box corners (within 1 px).
    corners = camera_from_global(snap.ego, CAM).apply(snap.vehicles.corners_global_m[0])
    uv, _ = project_to_pixels(corners, CAM.intrinsic)
    rows, cols = np.nonzero(frame.instance == 1)
    assert abs(cols.min() - uv[:, 0].min()) <= 1 and abs(cols.max() - uv[:, 0].max()) <= 1
    assert abs(rows.min() - uv[:, 1].min()) <= 1 and abs(rows.max() - min(uv[:, 1].max(), CAM.height_px - 1)) <= 1
    # Closed form: the rear face is a 2 m x 3 m rectangle at 14 m, i.e. fx * 2 / 14 pixels wide.
    assert cols.max() - cols.min() + 1 == pytest.approx(CAM.fx_px * width / distance_m, abs=1.5)


@pytest.mark.parametrize("yaw_rad", [0.35, -0.6])
def test_yawed_box_depth_matches_ray_plane_intersection(yaw_rad):
    e = ego(yaw_rad=0.9, position_m=(50.0, 20.0, 0.0))
    ahead = rotation_z(0.9) @ np.array([20.0, 1.0, 0.0]) + e.position_global_m
    snap = snapshot(boxes([dict(id="car", center=(ahead[0], ahead[1], 0.9), yaw=0.9 + yaw_rad,
                                size=(1.9, 4.6, 1.8))]), ego_state=e)
    frame = render(snap)
    rows, cols = np.nonzero(frame.instance == 1)
    assert len(rows) > 1000
    corners = snap.vehicles.corners_global_m[0]  # rear face (corners 2, 3, 6, 7) faces the ego
    rear_normal = -np.array([np.cos(0.9 + yaw_rad), np.sin(0.9 + yaw_rad), 0.0])
    side = 2 if yaw_rad > 0 else 3  # the side face seen from the ego: right (-y) or left (+y) of the box
    side_normal = rotation_z(0.9 + yaw_rad) @ np.array([0.0, -1.0 if side == 3 else 1.0, 0.0])
    rng = np.random.default_rng(0)
    for k in rng.choice(len(rows), 50, replace=False):
        uv = (cols[k], rows[k])
        candidates = [ray_plane_depth(CAM, e, uv, corners[2], rear_normal),
                      ray_plane_depth(CAM, e, uv, corners[3] if side == 2 else corners[2], side_normal),
                      ray_plane_depth(CAM, e, uv, corners[0], np.array([0.0, 0.0, 1.0]))]
        assert min(abs(frame.depth_m[rows[k], cols[k]] - d) for d in candidates) < 1e-3


@pytest.mark.parametrize("distance_m", [10.0, 280.0])  # near: one face at a time; far: the batched small faces
def test_nearer_box_wins_regardless_of_order(distance_m):
    near = dict(id="near", center=(distance_m, 0.0, 0.9), size=(1.8, 4.5, 1.8), color=(200, 0, 0))
    far = dict(id="far", center=(distance_m + 8, 0.6, 1.2), size=(2.5, 6.0, 2.4), color=(0, 0, 200))
    index = {"near": 1, "far": 2}
    a = render(snapshot(boxes([near, far])), index=index)
    b = render(snapshot(boxes([far, near])), index=index)
    np.testing.assert_array_equal(a.instance, b.instance)
    np.testing.assert_array_equal(a.depth_m, b.depth_m)
    assert (a.instance == 1).sum() > 0 and (a.instance == 2).sum() > 0
    # Where both project, the near box is seen: its rear face at distance - 2.25 m from the ego origin.
    u0, v0 = round(CAM.cx_px), round(CAM.cy_px)
    assert a.instance[v0, u0] == 1
    assert a.depth_m[v0, u0] == pytest.approx(distance_m - 2.25 - CAM.translation_ego_m[0], rel=1e-5)


def test_small_far_box_hidden_behind_large_near_box():
    # The far box projects to a few pixels (batched path), the near one is filled over its rectangle.
    near = dict(id="near", center=(12.0, 0.0, 1.5), size=(3.0, 4.5, 3.0))
    far = dict(id="far", center=(300.0, 0.0, 0.9), size=(1.8, 4.5, 1.8))
    index = {"near": 1, "far": 2}
    for rows in ([near, far], [far, near]):
        frame = render(snapshot(boxes(rows)), index=index)
        assert (frame.instance == 2).sum() == 0 and (frame.instance == 1).sum() > 10000
    alone = render(snapshot(boxes([far])), index=index)
    assert 0 < (alone.instance == 2).sum() < 200


def test_box_partly_behind_camera():
    # A truck in the left lane from 6 m behind to 6 m ahead of the ego: its right side crosses the camera plane.
    y_side = 3.5 - 1.25  # the truck's right face, seen by the camera
    snap = snapshot(boxes([dict(id="truck", category="vehicle.truck", center=(1.0, 3.5, 1.8),
                                size=(2.5, 12.0, 3.6))]))
    frame = render(snap)
    rows, cols = np.nonzero(frame.instance == 1)
    assert len(rows) > 10000 and cols.min() == 0  # fills the left edge of the image
    assert np.all(np.isfinite(frame.depth_m)) and frame.depth_m[rows, cols].min() > 0
    for k in np.random.default_rng(1).choice(len(rows), 30, replace=False):
        expected = ray_plane_depth(CAM, snap.ego, (cols[k], rows[k]), np.array([0.0, y_side, 0.0]),
                                   np.array([0.0, -1.0, 0.0]))
        assert frame.depth_m[rows[k], cols[k]] == pytest.approx(expected, rel=1e-4)


def test_box_entirely_behind_camera_is_not_drawn():
    frame = render(snapshot(boxes([dict(id="behind", center=(-10.0, 0.0, 0.75))])))
    assert np.all(frame.instance == 0)


def test_same_seed_same_frame_and_seed_changes_noise():
    snap = highway(n_vehicles=12, n_guardrail=60)
    a, b, c = render(snap, seed=5), render(snap, seed=5), render(snap, seed=6)
    np.testing.assert_array_equal(a.rgb, b.rgb)
    np.testing.assert_array_equal(a.depth_m, b.depth_m)
    np.testing.assert_array_equal(a.instance, b.instance)
    assert np.any(a.rgb != c.rgb)
    np.testing.assert_array_equal(a.depth_m, c.depth_m)  # geometry does not depend on the seed


def test_look_sky_road_marking_and_tail_lights():
    snap = highway(n_vehicles=1, n_guardrail=0)
    frame = render(snap)
    rgb = frame.rgb.astype(int)
    sky, road = rgb[:300].reshape(-1, 3).mean(axis=0), rgb[850:, 700:900].reshape(-1, 3).mean(axis=0)
    assert sky[2] > sky[0] + 30  # blue sky
    assert abs(road[0] - road[2]) < 15 and road.mean() < 130  # grey asphalt
    # The dashed line at y = 2 m starts a 3 m dash every 12 m from x = -150 m: x = 7.5 m is paint, 13 m is a gap.
    to_camera = camera_from_global(snap.ego, CAM)
    uv, _ = project_to_pixels(to_camera.apply(np.array([[7.5, 2.0, 0.0], [13.0, 2.0, 0.0]])), CAM.intrinsic)
    (ud, vd), (ug, vg) = np.round(uv).astype(int)
    assert rgb[vd, ud].mean() > 190 and rgb[vg, ug].mean() < 130
    # The leading car shows red tail lights: pixels of its instance that are clearly red.
    car = frame.instance == 1
    red = (rgb[..., 0] > 150) & (rgb[..., 1] < 80) & car
    assert red.sum() > 50


def test_instance_index_must_cover_every_box():
    snap = snapshot(boxes([dict(id="a", center=(20.0, 0.0, 0.75))]))
    with pytest.raises(InstanceIndexError, match="'a'"):
        render(snap, index={"b": 1})
    with pytest.raises(InstanceIndexError, match="1..65535"):
        render(snap, index={"a": 0})
