"""Statistics read from raw radar `.pcd` files alone: what a user with loose real files can compare against.

Two sources of real radar files:
- a nuScenes dataroot: the keyframe sweeps of the configured radar channel (`sample['data'][channel]`);
- a folder of loose `.pcd` files (any channel, every point kept) and, optionally, a file-size list (lines
  `<path> <size in bytes>`, as `ls -l` style listings of a nuScenes release give): a radar pcd is a 4096-byte-aligned
  file of N 43-byte records (header, records, zero padding up to exactly 4096 + 43 N bytes), so N = (size - 4096) / 43
  gives the raw point count of every keyframe sweep of the channel without its contents.

Per-keyframe samples (`radar.keyframe_raw_count`, `radar.keyframe_at_cap`) come from the size list when one is
given, else from the files. Per-point samples (`radar.raw.*`) come from every point of every file read, no filter.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from star_vlm.data.pcd import COL, RADAR_FILTERS, read_radar_pcd
from star_vlm.errors import StarVLMError

PCD_BLOCK_BYTES = 4096  # the size of a radar pcd with no records: header + zero padding
PCD_RECORD_BYTES = 43
CLUSTER_CAP = 125  # the ARS 408 cluster list length in nuScenes radar files (real sweeps never exceed it)
CODE_FIELDS = ("invalid_state", "ambig_state", "dyn_prop", "pdh0", "x_rms", "y_rms", "vx_rms", "vy_rms")
KEYFRAME_STATISTICS = ("radar.keyframe_raw_count", "radar.keyframe_at_cap")
POINT_STATISTICS = ("radar.raw.range_m", "radar.raw.rcs_dbsm", "radar.raw.default_filter",
                    *(f"radar.raw.{f}" for f in CODE_FIELDS))
RADAR_FILE_KEYS = KEYFRAME_STATISTICS + POINT_STATISTICS


def count_from_size(size_bytes: int) -> int | None:
    """Raw point count N of a radar pcd of `size_bytes` (4096 + 43 N), or None if the size has another form."""
    n, rest = divmod(int(size_bytes) - PCD_BLOCK_BYTES, PCD_RECORD_BYTES)
    return n if n >= 0 and rest == 0 else None


def read_size_list(path: str | Path, channel: str) -> np.ndarray:
    """(K,) raw point counts of the keyframe pcds of `channel` listed in a size list (`samples/<channel>/...pcd size`).

    A malformed line (not two fields, a size that is not an integer, a radar pcd size not of the form 4096 + 43 N)
    raises StarVLMError naming the file, the line and the field.
    """
    path = Path(path)
    if not path.is_file():
        raise StarVLMError(f"{path}: size list not found")
    counts = []
    marker = f"samples/{channel}/"
    for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
        if not line.strip():
            continue
        parts = line.split()
        if len(parts) != 2:
            raise StarVLMError(f"{path}:{number}: field 'line' must be '<path> <size>', got {line.strip()[:80]!r}")
        name, size = parts
        if not size.isdigit():
            raise StarVLMError(f"{path}:{number}: field 'size' of {name} is not a byte count: {size!r}")
        if marker not in name or not name.endswith(".pcd"):
            continue
        n = count_from_size(int(size))
        if n is None:
            raise StarVLMError(f"{path}:{number}: field 'size' {size} of {name} is not 4096 + 43 N bytes")
        counts.append(n)
    if not counts:
        raise StarVLMError(f"{path}: field 'path': no line names a {marker}*.pcd file")
    return np.asarray(counts, dtype=np.float64)


def loose_pcd_files(folder: str | Path) -> list[Path]:
    """Every `.pcd` under `folder` (sorted); StarVLMError if the folder is missing or holds none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise StarVLMError(f"{folder}: real radar folder not found")
    files = sorted(p for p in folder.rglob("*.pcd") if p.is_file())
    if not files:
        raise StarVLMError(f"{folder}: no .pcd file in the folder (give a nuScenes dataroot or loose radar pcds)")
    return files


def _raw_points(paths: list[Path]) -> tuple[np.ndarray, np.ndarray]:
    """(P, 18) every point of the files (no filter) and (F,) the count of each file."""
    parts = [read_radar_pcd(p, "all")[0] for p in paths]
    counts = np.array([len(p) for p in parts], dtype=np.float64)
    points = np.concatenate(parts) if parts else np.zeros((0, len(COL)))
    return points, counts


def radar_file_samples(paths: list[Path], keyframe_counts: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Samples of RADAR_FILE_KEYS from raw pcd files; per-keyframe counts from `keyframe_counts` if given."""
    points, counts = _raw_points(paths)
    counts = counts if keyframe_counts is None else np.asarray(keyframe_counts, dtype=np.float64)
    invalid_ok, dyn_ok, ambig_ok = RADAR_FILTERS["default"]
    kept = (np.isin(points[:, COL["invalid_state"]], invalid_ok) & np.isin(points[:, COL["dyn_prop"]], dyn_ok)
            & np.isin(points[:, COL["ambig_state"]], ambig_ok))
    out = {
        "radar.keyframe_raw_count": counts,
        "radar.keyframe_at_cap": np.where(counts >= CLUSTER_CAP, "at_cap", "below_cap"),
        "radar.raw.range_m": np.hypot(points[:, COL["x"]], points[:, COL["y"]]),
        "radar.raw.rcs_dbsm": points[:, COL["rcs"]].copy(),
        "radar.raw.default_filter": np.where(kept, "kept", "dropped"),
    }
    for field in CODE_FIELDS:
        out[f"radar.raw.{field}"] = points[:, COL[field]].astype(int).astype(str)
    return out


def keyframe_pcd_paths(nusc, channel: str) -> list[Path]:
    """The keyframe pcd of `channel` of every sample of an open dataset that has one (existing files only)."""
    paths = []
    for sample in nusc.sample:
        token = sample["data"].get(channel)
        if token is None:
            continue
        path = Path(nusc.dataroot) / nusc.get("sample_data", token)["filename"]
        if path.is_file():
            paths.append(path)
    return paths
