"""Marker tip exactly at the pixel; focal unification round trips and matches a re-projection."""
import numpy as np
import pytest

from star_vlm.config import MarkerSection
from star_vlm.qa.focal import focal_map, resize_to_working, to_original_px, to_working_px, working_intrinsic
from star_vlm.qa.marker import arrow_direction, draw_arrow

RED = [255, 0, 0]


@pytest.mark.parametrize("pixel", [(300, 200), (2, 2), (637, 2), (2, 357), (637, 357), (320, 180)])
def test_arrow_tip_is_red_and_exactly_at_the_pixel(pixel):
    img = np.full((360, 640, 3), 128, np.uint8)
    out = draw_arrow(img, pixel, MarkerSection())
    x, y = pixel
    assert out[y, x].tolist() == RED
    back = arrow_direction(pixel, 640, 360, MarkerSection().length_px)
    # Nothing red beyond the tip (opposite to the arrow body), and the body is long enough to see.
    for step in (2, 4, 8):
        bx, by = np.rint(np.array(pixel) - back * step).astype(int)
        if 0 <= bx < 640 and 0 <= by < 360:
            assert out[by, bx].tolist() != RED
    red = np.all(out == RED, axis=2)
    assert red.sum() > 100
    ys, xs = np.nonzero(red)
    assert np.max(np.hypot(xs - x, ys - y)) >= 0.8 * MarkerSection().length_px
    assert img[y, x].tolist() == [128, 128, 128]  # input untouched


def test_arrow_body_points_into_the_image_near_borders():
    for pixel in [(0, 0), (639, 0), (0, 359), (639, 359)]:
        back = arrow_direction(pixel, 640, 360, 40)
        tail = np.array(pixel) + back * 40
        assert 0 <= tail[0] <= 639 and 0 <= tail[1] <= 359


def test_focal_scale_and_size():
    fmap = focal_map(1266.417, 1600, 900, 1000.0)
    assert fmap.scale == pytest.approx(1000.0 / 1266.417)
    assert (fmap.width_px, fmap.height_px) == (round(1600 * fmap.scale), round(900 * fmap.scale))
    img = np.zeros((900, 1600, 3), np.uint8)
    assert resize_to_working(img, fmap).shape == (fmap.height_px, fmap.width_px, 3)


def test_focal_mapping_round_trip():
    uv = np.array([[0.0, 0.0], [816.267, 491.507], [1599.0, 899.0]])
    s = 1000.0 / 1266.417
    np.testing.assert_allclose(to_original_px(to_working_px(uv, s), s), uv, atol=1e-9)


def test_working_pixels_equal_projection_with_resized_intrinsic():
    k = np.array([[1266.417, 0.0, 816.267], [0.0, 1266.417, 491.507], [0.0, 0.0, 1.0]])
    s = 1000.0 / 1266.417
    pts = np.array([[2.0, 1.0, 20.0], [-5.0, 0.3, 40.0]])
    uv = (pts @ k.T)[:, :2] / pts[:, 2:]
    k2 = working_intrinsic(k, s)
    assert k2[0, 0] == pytest.approx(1000.0)
    uv2 = (pts @ k2.T)[:, :2] / pts[:, 2:]
    np.testing.assert_allclose(to_working_px(uv, s), uv2, atol=1e-9)


@pytest.mark.parametrize("shrink_filter", ["linear", "area"])
def test_resize_moves_a_bright_pixel_where_the_map_says(shrink_filter):
    img = np.zeros((400, 800, 3), np.uint8)
    img[200:204, 500:504] = 255  # a 4x4 block centred at (501.5, 201.5)
    fmap = focal_map(2000.0, 800, 400, 1000.0)  # scale 0.5
    out = resize_to_working(img, fmap, shrink_filter)
    ys, xs = np.nonzero(out[..., 0] > 0)
    w = out[ys, xs, 0].astype(float)
    centre = np.array([np.sum(xs * w) / w.sum(), np.sum(ys * w) / w.sum()])
    np.testing.assert_allclose(centre, to_working_px(np.array([[501.5, 201.5]]), 0.5)[0], atol=0.05)
