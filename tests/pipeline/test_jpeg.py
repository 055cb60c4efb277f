"""The bench's JPEG codec (simplejpeg) decodes to the same pixels as OpenCV, and its files read back within JPEG
noise; non-JPEG and broken files are None, not an exception."""
from pathlib import Path

import cv2
import numpy as np
import pytest

from star_vlm.qa.jpeg import decode_rgb, encode_rgb, read_rgb

REAL = Path(__file__).resolve().parents[3] / "shared" / "reference" / "real-nuscenes" / "scene-0061-keyframe"


def test_decode_equals_opencv_on_real_nuscenes_and_a_synthetic_frame(tmp_path):
    paths = sorted(REAL.glob("*CAM_FRONT*.jpg"))[:1]
    rng = np.random.default_rng(0)
    image = cv2.GaussianBlur(rng.integers(0, 256, (90, 160, 3), dtype=np.uint8), (5, 5), 2)
    synthetic = tmp_path / "s.jpg"
    cv2.imwrite(str(synthetic), image, [cv2.IMWRITE_JPEG_QUALITY, 90])
    for path in paths + [synthetic]:
        expected = cv2.imread(str(path))[..., ::-1]
        np.testing.assert_array_equal(read_rgb(str(path)), expected)
    if not paths:
        pytest.skip(f"real nuScenes reference frames not found under {REAL}; the synthetic frame was checked")


def test_encode_round_trip_and_bad_input(tmp_path):
    y, x = np.mgrid[0:64, 0:96]
    rgb = np.stack([x * 2, y * 3, (x + y)], axis=-1).astype(np.uint8)
    for chroma in ("444", "420"):
        back = decode_rgb(encode_rgb(rgb, 95, chroma))
        assert back.shape == rgb.shape and np.abs(back.astype(int) - rgb).mean() < 2.0
    png = tmp_path / "a.png"
    cv2.imwrite(str(png), rgb[..., ::-1])
    np.testing.assert_array_equal(read_rgb(str(png)), rgb)  # other formats through OpenCV, exactly
    assert decode_rgb(b"\xff\xd8 broken") is None and decode_rgb(b"") is None
    assert read_rgb(str(tmp_path / "missing.jpg")) is None
