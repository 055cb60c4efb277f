"""Atomic, deterministic file writers: every file is written to a temp file in its own folder, then `os.replace`d.

Determinism: JSON with sorted keys and floats rounded to fixed decimals; PNG and JPEG through OpenCV with fixed
parameters; `.npz` through a zip writer with a fixed entry date (numpy's own `savez` stamps the current time).
"""
from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path
from typing import Any

import cv2
import numpy as np

TEMP_SUFFIX = ".simradar-tmp"
FLOAT_DECIMALS = 6  # JSON floats: micrometres, micro-metres-per-second, 1e-6 quaternion components
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def write_bytes_atomic(path: Path, data: bytes) -> None:
    """Write `data` to `path` atomically (creating its folder)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temp = path.with_name(f".{path.name}{TEMP_SUFFIX}")
    with open(temp, "wb") as handle:
        handle.write(data)
    os.replace(temp, path)


def remove_temp_files(root: Path) -> int:
    """Delete temp files an interrupted run left under `root`; returns how many."""
    removed = 0
    for temp in Path(root).rglob(f"*{TEMP_SUFFIX}"):
        temp.unlink()
        removed += 1
    return removed


def rounded(value: Any, decimals: int = FLOAT_DECIMALS) -> Any:
    """`value` with every float (also numpy scalars and arrays) rounded to `decimals`, as plain JSON types."""
    if isinstance(value, dict):
        return {str(k): rounded(v, decimals) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [rounded(v, decimals) for v in value]
    if isinstance(value, np.ndarray):
        return rounded(value.tolist(), decimals)
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        out = round(float(value), decimals)
        return 0.0 if out == 0 else out  # no '-0.0'
    return value


def json_bytes(value: Any) -> bytes:
    """Deterministic JSON text: floats rounded, keys sorted, one-space indent."""
    return (json.dumps(rounded(value), sort_keys=True, indent=1, allow_nan=False) + "\n").encode("utf-8")


def write_json_atomic(path: Path, value: Any) -> None:
    write_bytes_atomic(path, json_bytes(value))


def encode_jpeg(rgb: np.ndarray, quality: int) -> bytes:
    """(H, W, 3) uint8 RGB -> baseline JPEG bytes at `quality` (deterministic)."""
    bgr = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()


def encode_png(image: np.ndarray) -> bytes:
    """(H, W) uint8/uint16 or (H, W, 3) uint8 RGB image -> PNG bytes (deterministic, lossless; zlib level 1 with the
    RLE strategy and the fixed SUB filter: the truth maps are piecewise constant, and OpenCV's default adaptive
    filtering costs 3x more time for smaller files)."""
    image = np.asarray(image)
    if image.ndim == 3:
        image = image[..., ::-1]
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(image), [cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_STRATEGY, cv2.IMWRITE_PNG_STRATEGY_RLE,
                                                                 cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_SUB])
    if not ok:
        raise ValueError("PNG encoding failed")
    return buf.tobytes()


def npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """An uncompressed `.npz` readable by `np.load` (no pickles), entries in the given order, fixed dates."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_STORED) as archive:
        for name, array in arrays.items():
            array = np.asarray(array)
            if array.dtype == object:
                raise ValueError(f"npz array '{name}' has dtype object; use fixed-width strings")
            entry = io.BytesIO()
            np.lib.format.write_array(entry, array, allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE)
            info.external_attr = 0o644 << 16
            archive.writestr(info, entry.getvalue())
    return buffer.getvalue()
