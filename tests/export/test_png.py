"""The truth PNG writer: lossless for every image kind it takes, read back by independent decoders (OpenCV's
libpng and Pillow) with the same values, dtype and shape; unsupported images refused."""
from __future__ import annotations

import io

import cv2
import numpy as np
import pytest
from PIL import Image

from simradar.export.files import encode_png
from simradar.export.truth import DEPTH_PNG_SCALE, depth_png


def _images():
    rng = np.random.default_rng(3)
    edges = np.array([[0, 1, 255, 256], [65534, 65535, 4660, 43981]], dtype=np.uint16)  # byte order shows here
    return [
        edges,
        rng.integers(0, 65536, (41, 67), dtype=np.uint16),
        rng.integers(0, 256, (9, 1), dtype=np.uint8),
        rng.integers(0, 256, (23, 31, 3), dtype=np.uint8),
        np.zeros((900, 1600), np.uint16),
    ]


@pytest.mark.parametrize("image", _images(), ids=lambda a: f"{a.shape}-{a.dtype}")
def test_decoders_read_back_the_same_values(image):
    data = encode_png(image)
    by_cv = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if image.ndim == 3:
        by_cv = cv2.cvtColor(by_cv, cv2.COLOR_BGR2RGB)  # OpenCV decodes to BGR; the file holds RGB
    by_pil = np.array(Image.open(io.BytesIO(data)))
    for decoded in (by_cv, by_pil.astype(image.dtype) if image.dtype == np.uint16 else by_pil):
        assert decoded.shape == image.shape and np.array_equal(decoded, image)
    assert by_cv.dtype == image.dtype


def test_same_image_same_bytes():
    image = _images()[1]
    assert encode_png(image) == encode_png(image.copy())


def test_depth_png_values_follow_the_kitti_convention():
    depth_m = np.array([[0.0, 0.1, 1.0 / 512, 10.0], [255.99, 300.0, np.nan, 12.3456]], dtype=np.float32)
    decoded = cv2.imdecode(np.frombuffer(depth_png(depth_m), np.uint8), cv2.IMREAD_UNCHANGED)
    expected = [[0, round(0.1 * 256), 1, 2560], [round(255.99 * 256), 65535, 0, round(12.3456 * 256)]]
    assert decoded.dtype == np.uint16 and decoded.tolist() == expected
    assert DEPTH_PNG_SCALE == 256.0


@pytest.mark.parametrize("bad", [np.zeros((4, 4), np.float32), np.zeros((4, 4, 3), np.uint16),
                                 np.zeros((4, 4, 4), np.uint8)])
def test_unsupported_images_are_refused(bad):
    with pytest.raises(ValueError, match="encode_png"):
        encode_png(bad)


def _depth_cases() -> list[np.ndarray]:
    rng = np.random.default_rng(5)
    frame = rng.uniform(0.0, 300.0, (90, 160)).astype(np.float32)
    frame[rng.random(frame.shape) < 0.2] = 0.0
    # Values at the rounding edges: k / 256 +- one float32 step, and (k + 0.5) / 256 (ties), plus the specials.
    k = np.arange(1, 4000, 7, dtype=np.float32) / np.float32(256)
    edges = np.concatenate([k, np.nextafter(k, np.float32(0)), np.nextafter(k, np.float32(1e9)),
                            (k * 256 + np.float32(0.5)) / 256,
                            np.array([np.nan, np.inf, -np.inf, -1.0, 1e-30, 255.998, 256.0, 1e30], np.float32)])
    return [frame, edges.reshape(1, -1), np.zeros((3, 0), np.float32)]


@pytest.mark.parametrize("depth_m", _depth_cases(), ids=lambda a: str(a.shape))
def test_compiled_depth_png_has_the_numpy_writers_bytes(depth_m):
    from simradar.export import png_rows

    if not png_rows.AVAILABLE:
        pytest.skip("numba not installed")
    assert depth_png(depth_m) == depth_png(depth_m, use_numba=False)


@pytest.mark.parametrize("image", [im for im in _images() if im.dtype == np.uint16], ids=lambda a: str(a.shape))
def test_compiled_uint16_png_has_the_numpy_writers_bytes(image):
    from simradar.export import png_rows

    if not png_rows.AVAILABLE:
        pytest.skip("numba not installed")
    assert encode_png(image) == encode_png(image, use_numba=False)
    assert encode_png(image[:, ::2]) == encode_png(image[:, ::2], use_numba=False)  # a strided view
