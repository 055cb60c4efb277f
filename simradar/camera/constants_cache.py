"""A per-machine disk cache of a camera's constant arrays (`background.camera_constants`, `texture.ground_grain`).

Computing them costs about 1 CPU second at the start of every process for a 1600 x 900 camera (the grain tile,
the shaded backgrounds, the noise tile); read back memory-mapped they cost milliseconds, which matters for the
short processes a sharded run starts (docs/SCALE.md). The arrays are the ones the computation returns, bit for bit.

Key: SHA-256 of the entry's name, its parameters (the camera config as JSON), the source text of the modules that
compute the arrays and the numpy and OpenCV versions, so a changed formula or library gets a new entry. An entry is
a folder of `.npy` files, written under a temp name and renamed into place (atomic; of two processes writing the
same entry the first rename wins). Arrays come back read-only. `SIMRADAR_CACHE_DIR` names the folder (default
`$XDG_CACHE_HOME/simradar/camera`, else `~/.cache/simradar/camera`); `SIMRADAR_CACHE_DIR=off` turns the cache off.
At most `MAX_ENTRIES` entries are kept (the least recently used go first). Any failure to read or write an entry
falls back to computing the arrays.
"""
from __future__ import annotations

import hashlib
import importlib
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

import cv2
import numpy as np

MAX_ENTRIES = 16
ENV_VAR = "SIMRADAR_CACHE_DIR"


def cache_dir() -> Path | None:
    """The cache folder, None when the cache is off."""
    value = os.environ.get(ENV_VAR)
    if value is not None:
        return None if value.strip().lower() in ("", "off") else Path(value)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "simradar" / "camera"


def entry_key(name: str, parameters: str, modules: Iterable[str]) -> str:
    digest = hashlib.sha256()
    for part in (name, parameters, np.__version__, cv2.__version__):
        digest.update(part.encode() + b"\0")
    for module in modules:
        digest.update(Path(importlib.import_module(module).__file__).read_bytes() + b"\0")
    return f"{name}-{digest.hexdigest()[:32]}"


def _read(folder: Path) -> dict[str, np.ndarray]:
    arrays = {}
    for path in sorted(folder.glob("*.npy")):
        arrays[path.stem] = np.asarray(np.load(path, mmap_mode="r", allow_pickle=False))
    if not arrays:
        raise ValueError(f"{folder}: empty cache entry")
    try:
        os.utime(folder)  # recently used (a read-only cache stays usable)
    except OSError:
        pass
    return arrays


def _write(root: Path, folder: Path, arrays: dict[str, np.ndarray]) -> None:
    root.mkdir(parents=True, exist_ok=True)
    temp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=root))
    try:
        for name, array in arrays.items():
            np.save(temp / f"{name}.npy", np.asarray(array), allow_pickle=False)
        os.rename(temp, folder)  # fails if another process got there first: keep its entry
    except OSError:
        shutil.rmtree(temp, ignore_errors=True)
        return
    entries = sorted((p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")),
                     key=lambda p: p.stat().st_mtime)
    for old in entries[:-MAX_ENTRIES]:
        shutil.rmtree(old, ignore_errors=True)


def cached_arrays(name: str, parameters: str, modules: Iterable[str],
                  compute: Callable[[], dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """`compute()` (a dict of arrays, names usable as file names), read from the cache when it holds the entry
    of (`name`, `parameters`, the source of `modules`), else computed and stored. All arrays read-only."""
    root = cache_dir()
    folder = None if root is None else root / entry_key(name, parameters, modules)
    if folder is not None and folder.is_dir():
        try:
            return _read(folder)
        except (OSError, ValueError):
            pass
    arrays = compute()
    for array in arrays.values():
        array.flags.writeable = False
    if folder is not None:
        try:
            _write(root, folder, arrays)
        except OSError:
            pass
    return arrays
