"""The compiled full-frame passes (simradar.camera.fast) against the numpy/OpenCV reference path of render_frame."""
import numpy as np
import pytest

from camera_scenes import ego, highway, index_of
from simradar.camera import fast
from simradar.camera.config import CameraConfig, RenderConfig
from simradar.camera.render import render_frame

pytestmark = pytest.mark.skipif(not fast.AVAILABLE, reason="numba not installed")


def _both(snap, camera: CameraConfig, seed: int = 3):
    index = index_of(snap)
    return (render_frame(snap, camera, np.random.default_rng(seed), index, use_numba=True),
            render_frame(snap, camera, np.random.default_rng(seed), index, use_numba=False))


@pytest.mark.parametrize("sigma_dn", [2.5, 0.0])  # with sensor noise, and without (the convertScaleAbs branch)
@pytest.mark.parametrize("yaw_rad, position_m", [(0.0, (0.0, 0.0, 0.0)), (0.4, (37.3, -2.1, 0.0))])
def test_compiled_passes_match_the_reference(sigma_dn, yaw_rad, position_m):
    snap = highway(n_vehicles=20, n_guardrail=80)
    snap = type(snap)(snap.timestamp_us, ego(yaw_rad, position_m), snap.vehicles, snap.scenery, snap.road)
    camera = CameraConfig(render=RenderConfig(noise_sigma_dn=sigma_dn, exposure_jitter=0.2))
    compiled, reference = _both(snap, camera)
    np.testing.assert_array_equal(compiled.depth_m, reference.depth_m)
    np.testing.assert_array_equal(compiled.instance, reference.instance)
    # Same float32 formulas and rounding: equal, but OpenCV may fuse the exposure multiply-add (1 DN at a tie).
    diff = np.abs(compiled.rgb.astype(int) - reference.rgb)
    assert diff.max() <= 1 and np.mean(diff > 0) < 1e-4


def test_finish_pass_depth_is_the_reciprocal_and_zero_where_nothing():
    inverse = np.array([[0.0, 0.5, 0.125], [2.0, 1e-39, 0.0]], np.float32)  # 1e-39: the reciprocal overflows
    rgb = np.array([[[10, 200, 255]] * 3, [[0, 1, 128]] * 3], np.uint8)
    depth = np.empty_like(inverse)
    noise = np.full((4, 5, 3), 9, np.uint8)  # noise 9 less offset 8: +1 DN everywhere
    out = rgb.copy()
    fast.finish_pass(out, inverse, depth, 1.5, noise, 1, 2, 8)
    np.testing.assert_array_equal(depth, np.array([[0.0, 2.0, 8.0], [0.5, 0.0, 0.0]], np.float32))
    expected = np.clip(np.round(rgb * 1.5 + 1.0), 0, 255)  # 0.5 ties round to even, like OpenCV
    np.testing.assert_array_equal(out, expected)
