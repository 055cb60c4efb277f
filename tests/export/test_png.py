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
