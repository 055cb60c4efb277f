"""Open a nuScenes-format dataroot with the devkit, checking first what the devkit would only assert about."""
from __future__ import annotations

import contextlib
import gc
import io
import json
import operator
import weakref
from pathlib import Path

import numpy as np
from nuscenes.nuscenes import NuScenes
from pyquaternion import Quaternion

from star_vlm.errors import StarVLMError

TABLES = (
    "category", "attribute", "visibility", "instance", "sensor", "calibrated_sensor", "ego_pose", "log", "scene",
    "sample", "sample_data", "sample_annotation", "map",
)


def open_nuscenes(dataroot: str | Path, version: str) -> NuScenes:
    """The devkit's NuScenes object for DATAROOT/VERSION; StarVLMError naming the folder or table file if absent."""
    root = Path(dataroot)
    if not root.is_dir():
        raise StarVLMError(f"{root}: dataroot is not a directory")
    table_root = root / version
    if not table_root.is_dir():
        found = sorted(p.name for p in root.iterdir() if p.is_dir() and p.name.startswith("v1.0"))
        raise StarVLMError(f"{table_root}: version folder '{version}' not found (version folders here: {found})")
    for table in TABLES:
        path = table_root / f"{table}.json"
        if not path.is_file():
            raise StarVLMError(f"{path}: nuScenes table '{table}' is missing")
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            nusc = NuScenes(version=version, dataroot=str(root), verbose=False)
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, AssertionError, TypeError) as exc:
        bad = _malformed_table(table_root)
        if bad:
            raise StarVLMError(bad) from None
        raise StarVLMError(f"{table_root}: tables are inconsistent (devkit: {type(exc).__name__}: {exc})") from None
    # The tables are millions of long-lived dicts and lists that never become garbage while `nusc` lives; left in
    # the collected generations, every full collection walks them all (at paper scale that doubled the pipeline's
    # time per keyframe, measured in benchmarks/bench_pipeline.py). Frozen, the collector skips them, and forked
    # shard workers do not touch (and so copy) their pages.
    gc.freeze()
    return nusc


def _malformed_table(table_root: Path) -> str | None:
    """The first table file that is not a JSON list of objects with a 'token', as a message naming it (only called
    once the devkit has failed, so the tables are parsed a second time only on bad input)."""
    for table in TABLES:
        path = table_root / f"{table}.json"
        try:
            rows = json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            return f"{path}: table '{table}' is not valid JSON ({exc})"
        except UnicodeDecodeError:
            return f"{path}: table '{table}' is not UTF-8 text"
        if not isinstance(rows, list):
            return f"{path}: table '{table}' must be a JSON list of records, got a {type(rows).__name__}"
        bad = next((i for i, r in enumerate(rows) if not isinstance(r, dict) or "token" not in r), None)
        if bad is not None:
            return f"{path}: table '{table}' record {bad} is not an object with a 'token'"
    return None


def transform_matrix(translation: list[float], rotation_wxyz: list[float]) -> np.ndarray:
    """(4, 4) matrix taking child-frame points to the parent frame, from a nuScenes translation + quaternion."""
    out = np.eye(4)
    out[:3, :3] = Quaternion(rotation_wxyz).rotation_matrix
    out[:3, 3] = np.asarray(translation, dtype=float)
    return out


def get_record(nusc: NuScenes, table: str, token: str, context: str) -> dict:
    """nusc.get with a StarVLMError naming the table, the token and what referred to it."""
    try:
        return nusc.get(table, token)
    except KeyError:
        raise StarVLMError(f"{Path(nusc.dataroot) / nusc.version / (table + '.json')}: no record with token "
                           f"'{token}' (referred to by {context})") from None


_RECORDS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # nusc -> {table: {token: record}}


def token_records(nusc: NuScenes, table: str) -> dict[str, dict]:
    """token -> record of one table, built once per NuScenes object (a dict look-up instead of `nusc.get`, whose two
    method calls per look-up made a sixth of the batch loader's time). Missing tokens raise KeyError, as nusc.get."""
    tables = _RECORDS.setdefault(nusc, {})
    if table not in tables:
        rows = getattr(nusc, table)
        tables[table] = dict(zip(map(operator.itemgetter("token"), rows), rows))
    return tables[table]


def records_of(nusc: NuScenes, table: str, tokens: list[str], context: str) -> list[dict]:
    """`get_record` of each token through `token_records`: the same records, the same error."""
    try:
        return list(map(token_records(nusc, table).__getitem__, tokens))
    except KeyError:
        return [get_record(nusc, table, t, context) for t in tokens]


def rotation_matrices(rotation_wxyz: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotation matrices of (N, 4) quaternions (w, x, y, z), normalised first (as pyquaternion does)."""
    q = rotation_wxyz / np.linalg.norm(rotation_wxyz, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1),
    ], axis=1)


def transform_matrices(translation_m: np.ndarray, rotation_wxyz: np.ndarray) -> np.ndarray:
    """(N, 4, 4) `transform_matrix` of (N, 3) translations and (N, 4) quaternions."""
    out = np.zeros((len(translation_m), 4, 4))
    out[:, :3, :3] = rotation_matrices(rotation_wxyz.reshape(-1, 4))
    out[:, :3, 3] = translation_m
    out[:, 3, 3] = 1.0
    return out
