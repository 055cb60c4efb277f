"""Images of the QA records at the working resolution: plain frames (written once each) and marked keyframe copies
(written only with `materialize`; otherwise the readers of `star_vlm.qa.frames` draw the arrow on the plain frame).

All paths returned are relative to the output directory. Files are written atomically (temporary name + rename).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from star_vlm.config import BenchConfig
from star_vlm.data.loader import SampleError
from star_vlm.data.records import CameraFrame
from star_vlm.jsonio import write_bytes_atomic
from star_vlm.qa.focal import FocalMap, focal_map, resize_to_working
from star_vlm.qa.jpeg import encode_rgb, read_rgb
from star_vlm.qa.marker import draw_arrow


class ImageStore:
    """Reads camera frames, resizes them to f_norm, draws markers and writes JPEGs under OUT/images/."""

    def __init__(self, out_dir: Path, cfg: BenchConfig, materialize: bool = False):
        self.out_dir = Path(out_dir)
        self.cfg = cfg
        self.materialize = materialize
        self._written: set[str] = set()
        self._cache: tuple[str, np.ndarray] | None = None  # the last working image (RGB), by camera token

    def focal(self, frame: CameraFrame) -> FocalMap:
        return focal_map(frame.intrinsic[0, 0], frame.width_px, frame.height_px, self.cfg.image.f_norm_px)

    def working_image(self, frame: CameraFrame) -> np.ndarray:
        """(H', W', 3) uint8 RGB at the working resolution; SampleError naming the file if unreadable."""
        if self._cache and self._cache[0] == frame.token:
            return self._cache[1]
        rgb = read_rgb(frame.path)
        if rgb is None:
            raise SampleError(f"{frame.path}: camera image missing or not decodable (sample_data {frame.token})",
                              frame.path)
        if rgb.shape[:2] != (frame.height_px, frame.width_px):
            raise SampleError(f"{frame.path}: image is {rgb.shape[1]}x{rgb.shape[0]}, sample_data {frame.token} "
                              f"fields 'width'/'height' say {frame.width_px}x{frame.height_px}", frame.path)
        rgb = resize_to_working(rgb, self.focal(frame), self.cfg.image.resize)
        self._cache = (frame.token, rgb)
        return rgb

    def plain(self, frame: CameraFrame) -> str:
        """Relative path of the unmarked working-resolution frame (written on first use)."""
        rel = f"images/frames/{frame.token}.jpg"
        if rel not in self._written:
            # 4:2:0 as the nuScenes JPEGs themselves: no marker is ever drawn into these files
            write_bytes_atomic(self.out_dir / rel, encode_rgb(self.working_image(frame), self.cfg.image.jpeg_quality,
                                                              "420"))
            self._written.add(rel)
        return rel

    def marked(self, frame: CameraFrame, pixel: tuple[int, int], name: str) -> str:
        """Relative path of the copy of the keyframe with the red arrow's tip at the working-resolution pixel
        (written only when materializing)."""
        rel = f"images/marked/{frame.token}/{name}.jpg"
        if self.materialize and rel not in self._written:
            image = draw_arrow(self.working_image(frame), pixel, self.cfg.marker)
            # 4:4:4: chroma subsampling would smear the thin red arrow tip into its neighbours
            write_bytes_atomic(self.out_dir / rel, encode_rgb(image, self.cfg.image.jpeg_quality, "444"))
            self._written.add(rel)
        return rel
