"""JPEG decoding and encoding of the bench images through libjpeg-turbo (simplejpeg): about twice as fast as
OpenCV's imdecode here and bitwise the same pixels (both are libjpeg-turbo with its default accurate DCT and fancy
upsampling; checked on sim and real nuScenes frames in tests). Other formats (PNG, ...) go through OpenCV."""
from __future__ import annotations

import cv2
import numpy as np
import simplejpeg


def decode_rgb(data: bytes) -> np.ndarray | None:
    """(H, W, 3) uint8 RGB of an encoded image, or None if it cannot be decoded."""
    if data[:2] == b"\xff\xd8":
        try:
            return simplejpeg.decode_jpeg(data, colorspace="RGB")
        except ValueError:
            return None
    bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR) if data else None
    return None if bgr is None else cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def read_rgb(path: str) -> np.ndarray | None:
    """decode_rgb of a file; None if it is missing or cannot be decoded."""
    try:
        with open(path, "rb") as fh:
            return decode_rgb(fh.read())
    except OSError:
        return None


def encode_rgb(rgb: np.ndarray, quality: int, chroma: str) -> bytes:
    """JPEG bytes of an RGB image; chroma '444' (no subsampling) or '420'."""
    return simplejpeg.encode_jpeg(np.ascontiguousarray(rgb), quality=quality, colorspace="RGB",
                                  colorsubsampling=chroma)
