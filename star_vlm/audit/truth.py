"""Readers for the simulator's truth files beside a `v1.0-sim` dataroot (see issue 2 / docs/DATA_LAYOUT.md).

The audits read truth only through these files, never through `simradar`. Every reader checks what it needs and
raises StarVLMError naming the file and the field. Layout, relative to the dataroot:

- `truth/<radar channel>/<pcd stem>.npz`: arrays aligned with the pcd rows (`RadarTruth`);
- `truth/<camera channel>/<jpg stem>_depth.png` (uint16, metres x 256) and `_instance.png` (uint16 index + 1);
- `truth/instances.json`: the strings that instance-map values (1-based) index;
- `truth/<version>/ego_motion.json`, `truth/<version>/annotation_motion.json`: per-token motion records.
"""
from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

import cv2
import numpy as np

from star_vlm.data.tables import transform_matrix
from star_vlm.errors import StarVLMError
from star_vlm.jsonio import read_json

DEPTH_SCALE = 256.0  # depth png value per metre (KITTI convention), 0 = no surface
KIND_NAMES = ("vehicle", "scenery", "clutter", "ghost", "underbody")  # truth `kind` codes 0..4


def truth_root(dataroot: str | Path) -> Path:
    """DATAROOT/truth, or StarVLMError naming the missing path (real nuScenes has no truth)."""
    root = Path(dataroot) / "truth"
    if not root.is_dir():
        raise StarVLMError(f"{root}: truth folder not found (audits need a simulated dataroot written by simradar)")
    return root


@dataclass(frozen=True)
class RadarTruth:
    """Truth of one radar sweep, one row per pcd row (file order)."""

    path: str
    position_radar_m: np.ndarray  # (N, 3) true scatterer point at the sweep time, radar frame, before noise
    radial_velocity_mps: np.ndarray  # (N,) true radial velocity relative to the (moving) sensor, + = receding
    radial_velocity_comp_mps: np.ndarray  # (N,) true radial velocity after ego-motion compensation
    kind: np.ndarray  # (N,) uint8, index into KIND_NAMES
    instance_token: np.ndarray  # (N,) str, '' where none
    moving: np.ndarray  # (N,) bool: the scatterer's body moves faster than 0.2 m/s (world frame)
    visible: np.ndarray  # (N,) bool: visible in `camera_token`'s frame
    camera_token: str  # CAM_FRONT sample_data token that `visible` refers to

    def __len__(self) -> int:
        return len(self.kind)


_RADAR_ARRAYS = {  # name -> (trailing shape, numpy kind letters accepted)
    "position_radar_m": ((3,), "fiu"),
    "radial_velocity_mps": ((), "fiu"),
    "radial_velocity_comp_mps": ((), "fiu"),
    "kind": ((), "iu"),
    "instance_token": ((), "U"),
    "moving": ((), "b"),
    "visible": ((), "b"),
}


def _load_npz(path: Path) -> dict[str, np.ndarray]:
    if not path.is_file():
        raise StarVLMError(f"{path}: radar truth file not found")
    try:
        with np.load(path, allow_pickle=False) as archive:
            return {name: archive[name] for name in archive.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise StarVLMError(f"{path}: not a readable .npz ({exc})") from None


def read_radar_truth(path: str | Path) -> RadarTruth:
    """One `truth/<channel>/<pcd stem>.npz`, every array checked for presence, dtype and length."""
    path = Path(path)
    arrays = _load_npz(path)
    if "camera_token" not in arrays:
        raise StarVLMError(f"{path}: field 'camera_token' missing (fields: {sorted(arrays)})")
    camera = np.asarray(arrays["camera_token"]).reshape(-1)
    if camera.dtype.kind != "U" or len(set(camera.tolist())) > 1:
        raise StarVLMError(f"{path}: field 'camera_token' must be one string, got {camera.dtype} {camera[:3]}")
    out: dict[str, np.ndarray] = {}
    length = None
    for name, (trailing, kinds) in _RADAR_ARRAYS.items():
        if name not in arrays:
            raise StarVLMError(f"{path}: field '{name}' missing (fields: {sorted(arrays)})")
        array = arrays[name]
        if array.dtype.kind not in kinds or array.shape[1:] != trailing or array.ndim != 1 + len(trailing):
            raise StarVLMError(f"{path}: field '{name}' has dtype {array.dtype} shape {array.shape}, "
                               f"expected (N{', ' if trailing else ''}{', '.join(map(str, trailing))})")
        if length is not None and len(array) != length:
            raise StarVLMError(f"{path}: field '{name}' has {len(array)} rows, other fields have {length}")
        length = len(array)
        if array.dtype.kind == "f" and not np.isfinite(array).all():
            raise StarVLMError(f"{path}: field '{name}' holds non-finite values")
        out[name] = array.astype(np.float64) if array.dtype.kind in "fiu" and name != "kind" else array
    kind = out["kind"].astype(np.uint8)
    if len(kind) and kind.max() >= len(KIND_NAMES):
        raise StarVLMError(f"{path}: field 'kind' has value {int(kind.max())}; valid 0..{len(KIND_NAMES) - 1}")
    out["kind"] = kind
    return RadarTruth(path=str(path), camera_token=str(camera[0]) if len(camera) else "", **out)


def radar_truth_path(dataroot: str | Path, channel: str, pcd_filename: str) -> Path:
    """DATAROOT/truth/<channel>/<pcd stem>.npz for a sample_data `filename`."""
    return truth_root(dataroot) / channel / f"{PurePosixPath(pcd_filename).stem}.npz"


def read_png16(path: Path, what: str) -> np.ndarray:
    if not path.is_file():
        raise StarVLMError(f"{path}: {what} truth image not found")
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None or image.ndim != 2 or image.dtype != np.uint16:
        desc = "unreadable" if image is None else f"{image.dtype} shape {image.shape}"
        raise StarVLMError(f"{path}: {what} truth must be a single-channel uint16 PNG, got {desc}")
    return image


def read_depth_m(dataroot: str | Path, channel: str, jpg_filename: str) -> np.ndarray:
    """(H, W) float64 depth along the optical axis, m; 0 where no surface."""
    path = truth_root(dataroot) / channel / f"{PurePosixPath(jpg_filename).stem}_depth.png"
    return read_png16(path, "depth").astype(np.float64) / DEPTH_SCALE


def read_instance_map(dataroot: str | Path, channel: str, jpg_filename: str) -> np.ndarray:
    """(H, W) int64: 0 = none, else 1-based index into `read_instances`."""
    path = truth_root(dataroot) / channel / f"{PurePosixPath(jpg_filename).stem}_instance.png"
    return read_png16(path, "instance").astype(np.int64)


def read_instances(dataroot: str | Path) -> tuple[str, ...]:
    """truth/instances.json: vehicle instance tokens and `scenery/...` ids; instance-map value v names entry v-1."""
    path = truth_root(dataroot) / "instances.json"
    data = read_json(path, "instance list")
    if not isinstance(data, list) or not all(isinstance(s, str) for s in data):
        raise StarVLMError(f"{path}: expected a JSON list of strings")
    return tuple(data)


@dataclass(frozen=True)
class EgoMotion:
    """Ego truth at one sample_data time."""

    timestamp_us: int
    velocity_ego_mps: np.ndarray  # (3,) velocity of the ego-frame origin, ego frame
    speed_mps: float
    yaw_rate_radps: float


@dataclass(frozen=True)
class AnnotationMotion:
    """Box truth at its sample's time."""

    velocity_global_mps: np.ndarray  # (3,) box-centre velocity, global frame
    yaw_rate_radps: float
    moving: bool


def _records(path: Path, what: str, fields: dict[str, type | tuple[type, ...]]) -> list[dict]:
    data = read_json(path, what)
    if not isinstance(data, list):
        raise StarVLMError(f"{path}: expected a JSON list of {what} records")
    for i, row in enumerate(data):
        if not isinstance(row, dict):
            raise StarVLMError(f"{path}: record {i} is not an object")
        for name, types in fields.items():
            if name not in row:
                raise StarVLMError(f"{path}: record {i}: field '{name}' missing")
            value = row[name]
            if isinstance(value, bool) and bool not in (types if isinstance(types, tuple) else (types,)):
                raise StarVLMError(f"{path}: record {i}: field '{name}' must not be a boolean")
            if not isinstance(value, types):
                raise StarVLMError(f"{path}: record {i}: field '{name}' has type {type(value).__name__}")
    return data


def _vector3(path: Path, i: int, name: str, value: list) -> np.ndarray:
    vec = np.asarray(value, dtype=float) if all(isinstance(v, (int, float)) for v in value) else np.zeros(0)
    if vec.shape != (3,) or not np.isfinite(vec).all():
        raise StarVLMError(f"{path}: record {i}: field '{name}' must be 3 finite numbers, got {value!r}")
    return vec


def read_ego_motion(dataroot: str | Path, version: str) -> dict[str, EgoMotion]:
    """truth/<version>/ego_motion.json by sample_data token."""
    path = truth_root(dataroot) / version / "ego_motion.json"
    rows = _records(path, "ego motion", {"sample_data_token": str, "timestamp": int, "velocity_ego_mps": list,
                                         "speed_mps": (int, float), "yaw_rate_radps": (int, float)})
    return {r["sample_data_token"]: EgoMotion(int(r["timestamp"]), _vector3(path, i, "velocity_ego_mps",
                                                                            r["velocity_ego_mps"]),
                                              float(r["speed_mps"]), float(r["yaw_rate_radps"]))
            for i, r in enumerate(rows)}


def read_annotation_motion(dataroot: str | Path, version: str) -> dict[str, AnnotationMotion]:
    """truth/<version>/annotation_motion.json by sample_annotation token."""
    path = truth_root(dataroot) / version / "annotation_motion.json"
    rows = _records(path, "annotation motion", {"sample_annotation_token": str, "velocity_global_mps": list,
                                                "yaw_rate_radps": (int, float), "moving": bool})
    return {r["sample_annotation_token"]: AnnotationMotion(_vector3(path, i, "velocity_global_mps",
                                                                    r["velocity_global_mps"]),
                                                           float(r["yaw_rate_radps"]), bool(r["moving"]))
            for i, r in enumerate(rows)}


class _Tables:
    """The few nuScenes tables the truth look-ups need, read as plain JSON and indexed by token."""

    def __init__(self, dataroot: Path, version: str):
        self.root = Path(dataroot) / version
        if not self.root.is_dir():
            raise StarVLMError(f"{self.root}: version folder '{version}' not found")
        self.sample_data = self._index("sample_data")
        self.calibrated_sensor = self._index("calibrated_sensor")
        self.ego_pose = self._index("ego_pose")
        self.sensor = self._index("sensor")
        self.annotation_by_key = {(a["sample_token"], a["instance_token"]): a
                                  for a in self._index("sample_annotation").values()}

    def _index(self, table: str) -> dict[str, dict]:
        path = self.root / f"{table}.json"
        rows = read_json(path, f"nuScenes table '{table}'")
        if not isinstance(rows, list) or not all(isinstance(r, dict) and "token" in r for r in rows):
            raise StarVLMError(f"{path}: expected a list of records with a 'token' field")
        return {r["token"]: r for r in rows}

    def get(self, table: str, token: str, context: str) -> dict:
        rows = getattr(self, table)
        if token not in rows:
            raise StarVLMError(f"{self.root / (table + '.json')}: no record with token '{token}' ({context})")
        return rows[token]

    def pose(self, sample_data_token: str, context: str) -> tuple[np.ndarray, np.ndarray, str]:
        """(global_from_ego (4, 4), ego_from_sensor (4, 4), channel) of one sample_data."""
        sd = self.get("sample_data", sample_data_token, context)
        ego = self.get("ego_pose", sd["ego_pose_token"], f"sample_data {sample_data_token}")
        cal = self.get("calibrated_sensor", sd["calibrated_sensor_token"], f"sample_data {sample_data_token}")
        channel = self.get("sensor", cal["sensor_token"], f"calibrated_sensor {cal['token']}")["channel"]
        return (transform_matrix(ego["translation"], ego["rotation"]),
                transform_matrix(cal["translation"], cal["rotation"]), channel)


def camera_velocity_global_mps(global_from_ego: np.ndarray, ego_from_camera: np.ndarray, ego: EgoMotion) -> np.ndarray:
    """(3,) true velocity of the camera origin, global frame: R_ge (v_ego + omega_z x t_camera), planar yaw rate."""
    omega_ego = np.array([0.0, 0.0, ego.yaw_rate_radps])
    return global_from_ego[:3, :3] @ (ego.velocity_ego_mps + np.cross(omega_ego, ego_from_camera[:3, 3]))


def anno_radial_velocity_truth_mps(
    query_global_m: np.ndarray, box_velocity_global_mps: np.ndarray, camera_global_m: np.ndarray,
    camera_velocity_global_mps_: np.ndarray,
) -> np.ndarray:
    """(M,) (v_box - v_camera) . u, u the unit ray camera -> query point; + = receding. Inputs (M, 3) or (3,)."""
    ray = np.atleast_2d(query_global_m) - camera_global_m
    unit = ray / np.linalg.norm(ray, axis=1, keepdims=True)
    return np.sum((np.atleast_2d(box_velocity_global_mps) - camera_velocity_global_mps_) * unit, axis=1)


def truth_for_qa_records(
    dataroot: str | Path, version: str, records: list[dict], query_height_m: float = 0.3
) -> dict[str, float | str]:
    """Exact truth label of each QA record (docs/QA_FORMAT.md), by record `id`.

    - radar radial_velocity: truth `radial_velocity_mps` of the pcd row (relative to the RADAR, its frame; the
      label the pipeline writes is the radar's (x vx + y vy) / r, so the truth is taken in the same frame);
    - radar motion: truth `moving` -> 'moving' / 'static';
    - anno radial_velocity: (v_box - v_camera) . u at the box query point (box centre, `query_height_m` above the
      box bottom), v_box from annotation_motion.json, v_camera from ego_motion.json at `camera_token`;
    - anno motion: annotation_motion `moving`; ego velocity: ego_motion `speed_mps` at `camera_token`, m/s.
    """
    dataroot = Path(dataroot)
    truth_root(dataroot)
    tables = _Tables(dataroot, version)
    ego_motion = read_ego_motion(dataroot, version)
    anno_motion = read_annotation_motion(dataroot, version)
    radar_cache: dict[str, RadarTruth] = {}
    out: dict[str, float | str] = {}
    for record in records:
        rid, task, source = record.get("id"), record.get("task"), record.get("source")
        context = f"QA record '{rid}'"
        if source == "radar":
            token = record["radar_token"]
            if token not in radar_cache:
                sd = tables.get("sample_data", token, context)
                channel = tables.pose(token, context)[2]
                radar_cache[token] = read_radar_truth(radar_truth_path(dataroot, channel, sd["filename"]))
            truth = radar_cache[token]
            row = int(record["point_index"])
            if not 0 <= row < len(truth):
                raise StarVLMError(f"{truth.path}: {context}: point_index {row} outside 0..{len(truth) - 1}")
            if task == "radial_velocity":
                out[rid] = float(truth.radial_velocity_mps[row])
            elif task == "motion":
                out[rid] = "moving" if truth.moving[row] else "static"
            else:
                raise StarVLMError(f"{context}: task '{task}' is not a radar task (motion, radial_velocity)")
        elif source == "anno":
            key = (record["sample_token"], record["instance_token"])
            if key not in tables.annotation_by_key:
                raise StarVLMError(f"{tables.root / 'sample_annotation.json'}: {context}: no annotation of "
                                   f"instance '{key[1]}' in sample '{key[0]}'")
            ann = tables.annotation_by_key[key]
            if ann["token"] not in anno_motion:
                raise StarVLMError(f"{dataroot / 'truth' / version / 'annotation_motion.json'}: no record for "
                                   f"sample_annotation '{ann['token']}' ({context})")
            motion = anno_motion[ann["token"]]
            if task == "motion":
                out[rid] = "moving" if motion.moving else "static"
            elif task == "radial_velocity":
                ego = _ego_at(ego_motion, dataroot, version, record["camera_token"], context)
                global_from_ego, ego_from_camera, _ = tables.pose(record["camera_token"], context)
                global_from_camera = global_from_ego @ ego_from_camera
                query = np.asarray(ann["translation"], float) + [0.0, 0.0, query_height_m - ann["size"][2] / 2]
                v_cam = camera_velocity_global_mps(global_from_ego, ego_from_camera, ego)
                out[rid] = float(anno_radial_velocity_truth_mps(query, motion.velocity_global_mps,
                                                                 global_from_camera[:3, 3], v_cam)[0])
            else:
                raise StarVLMError(f"{context}: task '{task}' is not an anno task (motion, radial_velocity)")
        elif source == "ego" and task == "ego_velocity":
            out[rid] = _ego_at(ego_motion, dataroot, version, record["camera_token"], context).speed_mps
        else:
            raise StarVLMError(f"{context}: unknown source/task '{source}'/'{task}'")
    return out


def _ego_at(ego_motion: dict[str, EgoMotion], dataroot: Path, version: str, token: str, context: str) -> EgoMotion:
    if token not in ego_motion:
        raise StarVLMError(f"{dataroot / 'truth' / version / 'ego_motion.json'}: no record for sample_data "
                           f"'{token}' ({context})")
    return ego_motion[token]
