"""The nuScenes radar `.pcd` format (v0.7, binary), as read by `nuscenes.utils.data_classes.RadarPointCloud.from_file`.

Layout, byte for byte that of real nuScenes radar files: an 11-line ASCII header, one packed 43-byte little-endian
record per point (`<fffbhfffffbbbbbbbb`), then zero bytes up to exactly 4096 + 43 N bytes in total, so that
N = (size - 4096) / 43 counts the points of a simulated file as of a real one (the devkit's reader needs at least one
byte after the last field; the padding, at least 4096 - header >= 3500 bytes, provides it).
A sweep without detections is written as a single point whose float fields are NaN, as real files do: the devkit
reads it as empty.
Points are (N,) structured arrays here; the (18, N) layout of the devkit exists only in its reader.
"""
from __future__ import annotations

import numpy as np

RADAR_FIELDS: tuple[tuple[str, str], ...] = (
    ("x", "<f4"),
    ("y", "<f4"),
    ("z", "<f4"),
    ("dyn_prop", "i1"),
    ("id", "<i2"),
    ("rcs", "<f4"),
    ("vx", "<f4"),
    ("vy", "<f4"),
    ("vx_comp", "<f4"),
    ("vy_comp", "<f4"),
    ("is_quality_valid", "i1"),
    ("ambig_state", "i1"),
    ("x_rms", "i1"),
    ("y_rms", "i1"),
    ("invalid_state", "i1"),
    ("pdh0", "i1"),
    ("vx_rms", "i1"),
    ("vy_rms", "i1"),
)
PCD_DTYPE = np.dtype(list(RADAR_FIELDS))  # packed: itemsize 43
assert PCD_DTYPE.itemsize == 43
PCD_BLOCK_BYTES = 4096  # a radar pcd is 4096 + 43 N bytes: header and zero padding fill the first 4096


class PcdError(ValueError):
    """Points that cannot be written as a nuScenes radar pcd (missing or extra fields)."""


def _header(n_points: int) -> bytes:
    names = " ".join(name for name, _ in RADAR_FIELDS)
    sizes = " ".join(str(np.dtype(t).itemsize) for _, t in RADAR_FIELDS)
    types = " ".join("F" if np.dtype(t).kind == "f" else "I" for _, t in RADAR_FIELDS)
    counts = " ".join("1" for _ in RADAR_FIELDS)
    lines = [
        "# .PCD v0.7 - Point Cloud Data file format",
        "VERSION 0.7",
        f"FIELDS {names}",
        f"SIZE {sizes}",
        f"TYPE {types}",
        f"COUNT {counts}",
        f"WIDTH {n_points}",
        "HEIGHT 1",
        "VIEWPOINT 0 0 0 1 0 0 0",
        f"POINTS {n_points}",
        "DATA binary",
    ]
    return ("\n".join(lines) + "\n").encode("ascii")


def empty_points() -> np.ndarray:
    """The single NaN point that stands for an empty sweep."""
    point = np.zeros(1, dtype=PCD_DTYPE)
    for name, type_ in RADAR_FIELDS:
        if np.dtype(type_).kind == "f":
            point[name] = np.nan
    return point


def encode_pcd(points: np.ndarray) -> bytes:
    """(N,) structured radar points with exactly the 18 nuScenes fields -> the bytes of a `.pcd` file."""
    names = points.dtype.names or ()
    if tuple(names) != tuple(name for name, _ in RADAR_FIELDS):
        raise PcdError(f"radar points must have fields {[n for n, _ in RADAR_FIELDS]} in order, got {list(names)}")
    packed = np.zeros(len(points), dtype=PCD_DTYPE)
    for name, _ in RADAR_FIELDS:
        packed[name] = points[name]
    if len(packed) == 0:
        packed = empty_points()
    header, records = _header(len(packed)), packed.tobytes()
    return header + records + bytes(PCD_BLOCK_BYTES - len(header))


def decode_pcd(data: bytes) -> np.ndarray:
    """The bytes of a `.pcd` written by `encode_pcd` -> (N,) structured points (N = 0 for the empty-sweep NaN point)."""
    lines = data.split(b"\n", 11)
    if len(lines) < 12 or lines[10] != b"DATA binary":
        raise PcdError("not an 11-line binary radar pcd header")
    n_points = int(lines[9].split()[1])
    body = lines[11]
    if len(data) != PCD_BLOCK_BYTES + n_points * PCD_DTYPE.itemsize:
        raise PcdError(f"pcd has {len(data)} bytes, expected 4096 + {n_points} x 43")
    points = np.frombuffer(body[: n_points * PCD_DTYPE.itemsize], dtype=PCD_DTYPE).copy()
    if n_points == 1 and np.isnan(points["x"][0]):
        return points[:0]
    return points
