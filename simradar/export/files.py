"""Atomic, deterministic file writers: every file is written to a temp file in its own folder, then `os.replace`d.

Determinism: JSON with sorted keys and floats rounded to fixed decimals; JPEG through OpenCV with fixed parameters,
PNG by `encode_png` (one zlib-ng stream at a fixed level); `.npz` through a zip writer with a fixed entry date
(numpy's own `savez` stamps the current time).
"""
from __future__ import annotations

import io
import json
import os
import struct
import zipfile
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from zlib_ng import zlib_ng

TEMP_SUFFIX = ".simradar-tmp"
FLOAT_DECIMALS = 6  # JSON floats: micrometres, micro-metres-per-second, 1e-6 quaternion components
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def write_bytes_atomic(path: Path, data: bytes) -> None:
    """Write `data` to `path` atomically (creating its folder)."""
    path = Path(path)
    temp = path.with_name(f".{path.name}{TEMP_SUFFIX}")
    try:
        handle = open(temp, "wb")
    except FileNotFoundError:  # the folder's first file (a folder check for every file costs more)
        path.parent.mkdir(parents=True, exist_ok=True)
        handle = open(temp, "wb")
    with handle:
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


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib_ng.crc32(data, zlib_ng.crc32(kind)))


def png_rows(image: np.ndarray) -> np.ndarray:
    """(H, W) uint8/uint16 or (H, W, 3) uint8 image -> (H, 1 + row bytes) uint8 PNG scanlines: each row the filter
    byte 0, then the samples big-endian (numpy; `png_rows.u16_rows` is the compiled one for (H, W) uint16)."""
    height, width = image.shape[:2]
    channels = 1 if image.ndim == 2 else 3
    rows = np.empty((height, width * channels * image.dtype.itemsize + 1), np.uint8)
    rows[:, 0] = 0
    rows[:, 1:].view(image.dtype.newbyteorder(">")).reshape(image.shape)[...] = image
    return rows


def _check_png_image(image: np.ndarray) -> None:
    if image.dtype not in (np.uint8, np.uint16) or not (image.ndim == 2 or (image.ndim == 3 and image.shape[2] == 3)):
        raise ValueError(f"encode_png takes (H, W) uint8/uint16 or (H, W, 3) uint8, got {image.shape} {image.dtype}")
    if image.ndim == 3 and image.dtype != np.uint8:
        raise ValueError("encode_png: RGB images must be uint8")


def png_from_rows(rows: np.ndarray, width: int, bit_depth: int, channels: int) -> bytes:
    """The PNG of scanlines `rows` (H, 1 + row bytes) uint8 (see `png_rows`): one zlib-ng level-1 stream."""
    colour_type = 0 if channels == 1 else 2  # greyscale / truecolour
    header = struct.pack(">IIBBBBB", width, rows.shape[0], bit_depth, colour_type, 0, 0, 0)
    return b"".join([PNG_SIGNATURE, _png_chunk(b"IHDR", header), _png_chunk(b"IDAT", zlib_ng.compress(rows, 1)),
                     _png_chunk(b"IEND", b"")])


def encode_png(image: np.ndarray, use_numba: bool = True) -> bytes:
    """(H, W) uint8/uint16 or (H, W, 3) uint8 RGB image -> PNG bytes (deterministic, lossless).

    Written here rather than by OpenCV: rows unfiltered (PNG filter 0) and one zlib-ng level-1 stream, 4-5x
    faster than OpenCV's libpng + zlib at its fastest settings on the piecewise-constant truth maps (see
    benchmarks/bench_generate.py), for files about 1.5x larger. Any PNG reader decodes the same values. The
    scanlines of (H, W) uint16 maps are built compiled where numba is installed and `use_numba` (the same bytes)."""
    from simradar.export import png_rows as compiled

    image = np.asarray(image)
    _check_png_image(image)
    channels = 1 if image.ndim == 2 else 3
    fast = use_numba and compiled.AVAILABLE and image.dtype == np.uint16 and image.ndim == 2
    rows = compiled.u16_rows(image) if fast else png_rows(image)
    return png_from_rows(rows, image.shape[1], 8 * image.dtype.itemsize, channels)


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
