"""The flow baseline against closed-form synthetic scenes (textured planes warped by known motion)."""
import cv2
import numpy as np

from star_vlm.baselines.flow import (
    FlowGeometry,
    _affine_flow,
    dense_flow_px,
    estimate_at_pixel,
    estimate_ego_forward_m,
)

GEOM = FlowGeometry(fx_px=500.0, fy_px=500.0, cx_px=320.0, cy_px=180.0, camera_height_m=1.5)
H, W = 360, 640


def _texture(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    small = rng.uniform(0, 255, (200, 200)).astype(np.float32)
    return cv2.GaussianBlur(cv2.resize(small, (2000, 2000), interpolation=cv2.INTER_LINEAR), (0, 0), 1.5)


def _sample(texture: np.ndarray, a_m: np.ndarray, b_m: np.ndarray, texel_m: float) -> np.ndarray:
    map_x = (a_m / texel_m + 1000).astype(np.float32)
    map_y = (b_m / texel_m + 200).astype(np.float32)
    return cv2.remap(texture, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)


def _ground_frame(texture, forward_m: float) -> np.ndarray:
    vv, uu = np.mgrid[0:H, 0:W].astype(np.float64)
    dv = np.maximum(vv - GEOM.cy_px, 0.5)
    z = GEOM.fy_px * GEOM.camera_height_m / dv
    x = (uu - GEOM.cx_px) * z / GEOM.fx_px
    img = _sample(texture, x, z + forward_m, 0.02)
    img[vv <= GEOM.cy_px] = 128
    return np.clip(img, 0, 255).astype(np.uint8)


def test_ego_speed_from_ground_flow_matches_translation():
    tex = _texture(0)
    speed_mps, dt_s = 10.0, 1.0 / 12
    f0, f1 = _ground_frame(tex, 0.0), _ground_frame(tex, speed_mps * dt_s)
    flow_px = dense_flow_px(f0, f1)
    # This small synthetic camera (f = 500 px) resolves its texture only up to ~15 m: use that band. The 90th
    # percentile reads a few % high on an unobstructed road.
    forward_m = estimate_ego_forward_m(flow_px, GEOM, near_m=6.0, far_m=15.0)
    assert abs(forward_m / dt_s - speed_mps) < 0.08 * speed_mps


def _scene_frame(ground_tex, object_tex, forward_m: float, object_depth_m: float) -> np.ndarray:
    """Ground plus a 2 m wide, 1.5 m tall fronto-parallel board standing on it, centred on the optical axis."""
    img = _ground_frame(ground_tex, forward_m).astype(np.float64)
    vv, uu = np.mgrid[0:H, 0:W].astype(np.float64)
    x_m = (uu - GEOM.cx_px) * object_depth_m / GEOM.fx_px
    y_m = (vv - GEOM.cy_px) * object_depth_m / GEOM.fy_px  # down from the camera
    on_board = (np.abs(x_m) < 1.0) & (y_m < GEOM.camera_height_m) & (y_m > GEOM.camera_height_m - 1.5)
    board = _sample(object_tex, x_m, y_m, 0.01)
    img[on_board] = board[on_board]
    return np.clip(img, 0, 255).astype(np.uint8)


def _estimate_board(ego_mps: float, board_mps: float):
    dt_s, z0_m = 1.0 / 12, 12.0
    gtex, otex = _texture(1), _texture(3)
    z1_m = z0_m + (board_mps - ego_mps) * dt_s
    f0 = _scene_frame(gtex, otex, 0.0, z0_m)
    f1 = _scene_frame(gtex, otex, ego_mps * dt_s, z1_m)
    u, v = 330.0, GEOM.cy_px + GEOM.fy_px * (GEOM.camera_height_m - 0.5) / z1_m  # 0.5 m above the ground
    est = estimate_at_pixel(dense_flow_px(f0, f1), u, v, GEOM, forward_m=ego_mps * dt_s, dt_s=dt_s)
    x, y = (u - GEOM.cx_px) / GEOM.fx_px, (v - GEOM.cy_px) / GEOM.fy_px
    radial_true = (board_mps - ego_mps) / np.sqrt(1 + x * x + y * y)  # closing speed along z, seen on the ray
    return est, z1_m, radial_true


def test_static_board_depth_radial_velocity_and_state():
    est, depth_true, radial_true = _estimate_board(ego_mps=8.0, board_mps=0.0)
    assert abs(est.depth_m - depth_true) / depth_true < 0.2  # flow smoothing blurs the contact row by a few px
    assert abs(est.radial_velocity_mps - radial_true) < 0.25 * abs(radial_true)
    assert not est.moving


def test_board_moving_with_the_ego_is_moving_with_zero_radial_velocity():
    est, depth_true, radial_true = _estimate_board(ego_mps=8.0, board_mps=8.0)
    assert abs(est.depth_m - depth_true) / depth_true < 0.2
    assert abs(est.radial_velocity_mps - radial_true) < 0.3
    assert est.moving


def test_receding_board_has_positive_radial_velocity():
    est, depth_true, radial_true = _estimate_board(ego_mps=5.0, board_mps=10.0)
    assert radial_true > 4.9
    assert abs(est.radial_velocity_mps - radial_true) < 0.3 * radial_true
    assert est.moving


def test_looming_divergence_gives_depth_rate():
    tex = _texture(2)
    z0_m, closing_mps, dt_s = 10.0, 6.0, 1.0 / 12
    vv, uu = np.mgrid[0:H, 0:W].astype(np.float64)

    def plane(z_m):
        return np.clip(_sample(tex, (uu - GEOM.cx_px) * z_m / GEOM.fx_px, (vv - GEOM.cy_px) * z_m / GEOM.fy_px, 0.01), 0, 255).astype(np.uint8)

    z1_m = z0_m - closing_mps * dt_s
    flow_px = dense_flow_px(plane(z0_m), plane(z1_m))
    _, divergence = _affine_flow(flow_px, 320, 180, 15)
    depth_prev_m = z1_m / (1 - divergence / 2)  # the estimator's looming relation
    assert abs((z1_m - depth_prev_m) / dt_s + closing_mps) < 0.1 * closing_mps
