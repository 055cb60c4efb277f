"""The frames a QA record shows, as the model sees them: `images` in order, the last one with its red arrow.

`star-vlm bench` writes the unmarked keyframe once (`clean_image`) and, unless run with `--materialize`, no marked
copy: the record's last image path then names the file `--materialize` would write, and the readers here draw the
arrow (`record.marker`, tip at `record.pixel`) on the clean keyframe when that file is absent. The drawing is the
one `--materialize` uses; only the JPEG re-encoding of a materialized file differs.
"""
from __future__ import annotations

import os

import numpy as np

from star_vlm.errors import StarVLMError
from star_vlm.qa.jpeg import read_rgb
from star_vlm.qa.marker import draw_arrow
from star_vlm.qa.schema import QARecord


def _read_rgb(path: str, record: QARecord) -> np.ndarray:
    rgb = read_rgb(path)
    if rgb is None:
        raise StarVLMError(f"{path}: image of record {record.id!r} missing or not decodable")
    return rgb


def is_lazy(record: QARecord, path: str) -> bool:
    """Whether `path` is the record's marked keyframe that was not materialized (drawn on read)."""
    return (path == record.images[-1] and record.marker is not None and record.pixel is not None
            and bool(record.clean_image) and not os.path.isfile(path))


def frame_rgb(record: QARecord, path: str) -> np.ndarray:
    """(H, W, 3) uint8 RGB of one of the record's `images` (the marked keyframe drawn if not materialized)."""
    if is_lazy(record, path):
        return draw_arrow(_read_rgb(record.clean_image, record), record.pixel, record.marker)
    return _read_rgb(path, record)


def keyframe_rgb(record: QARecord) -> np.ndarray:
    """The last frame (the keyframe with its arrow) as the model sees it."""
    return frame_rgb(record, record.images[-1])


def open_image(record: QARecord, path: str):
    """A PIL image of one of the record's `images` (file as is, or the drawn marked keyframe); PIL's lazy JPEG
    decoding (`draft`) stays available for the files."""
    from PIL import Image

    if is_lazy(record, path):
        return Image.fromarray(frame_rgb(record, path))
    try:
        return Image.open(path)
    except OSError as exc:
        raise StarVLMError(f"record {record.id!r}: cannot read image {path}: {exc}") from None
