"""A `KeyframeBatch` of many samples straight from the devkit's tables: the fast twin of `loader.load_keyframe`.

Per sample only the table walk is Python (tokens, prev links, file names); the rest is done once for the batch:
ego poses and calibrations converted in one vectorised quaternion pass per unique record, every pcd decoded from
one joined byte buffer with numpy (header parsed once per distinct header), box velocities of the whole annotation
table by vectorised finite differences (`AnnotationIndex`, the devkit's `box_velocity` rule), image files checked
against one listing per folder. A sample that any check would reject is loaded again by `load_keyframe`, whose
SampleError becomes its SkippedSample, so both paths skip the same samples for the same reasons; only a scene
start's too few camera frames (every scene's first keyframes) gets that error without the reload (`_Skip`)."""
from __future__ import annotations

import gc
import itertools
import operator
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from nuscenes.nuscenes import NuScenes

from star_vlm.config import BenchConfig
from star_vlm.data.batch import CameraColumns, KeyframeBatch, batch_from_records
from star_vlm.data.can_bus import can_pose_path, can_velocity_at
from star_vlm.data.loader import (
    SampleError,
    SkippedSample,
    _can_stream,
    load_keyframe,
    too_few_frames,
    velocity_pose_pair,
)
from star_vlm.data.pcd import COL, RADAR_COLUMNS, RADAR_FILTERS, _dtype, _header
from star_vlm.data.tables import records_of, token_records, rotation_matrices, transform_matrices
from star_vlm.errors import StarVLMError
from star_vlm.labels import attribute_motion

MAX_BOX_TIME_DIFF_S = 1.5  # devkit box_velocity default (doubled for a centred difference)


@dataclass(frozen=True)
class AnnotationIndex:
    """The sample_annotation table as arrays, built once per dataroot (token -> row, boxes, velocities)."""

    row: dict[str, int]
    tokens: list[str]
    instance_tokens: list[str]
    categories: list[str]
    sample_row: dict[str, int]  # sample token -> s
    sample_start: np.ndarray  # (S + 1,) int64: sample s's annotations are by_sample[sample_start[s]:sample_start[s+1]]
    by_sample: np.ndarray  # (T,) int64 rows ordered by sample, then by token (the reference loader's order)
    center_global_m: np.ndarray  # (T, 3)
    size_wlh_m: np.ndarray  # (T, 3)
    rotation_wxyz: np.ndarray  # (T, 4) box -> global quaternions (tables.rotation_matrices of a batch's rows)
    velocity_global_mps: np.ndarray  # (T, 3) = nusc.box_velocity of every row
    attribute_motion: np.ndarray  # (T,) int8

    masks: dict = field(default_factory=dict, compare=False, repr=False)  # prefixes -> category_mask (cache)

    def category_mask(self, prefixes: tuple[str, ...]) -> np.ndarray:
        """(T,) bool: whether each row's category starts with one of the prefixes (cfg.anno.category_prefixes);
        computed once per prefixes (a scene's batch must not cost a pass over the whole annotation table)."""
        if prefixes not in self.masks:
            self.masks[prefixes] = np.fromiter((c.startswith(prefixes) for c in self.categories), dtype=bool,
                                               count=len(self.categories))
        return self.masks[prefixes]


def _floats(rows: list, key: str, width: int) -> np.ndarray:
    """(T, width) float array of one list-valued field of every table row."""
    flat = itertools.chain.from_iterable(map(operator.itemgetter(key), rows))
    return np.fromiter(flat, dtype=float, count=width * len(rows)).reshape(-1, width)


def _lookup(table: dict, rows: list, key: str, missing: int | None = None) -> np.ndarray:
    """(T,) int64 table[row[key]] of every row (missing: the value of an absent key; None: KeyError)."""
    values = map(operator.itemgetter(key), rows)
    found = map(table.__getitem__, values) if missing is None else map(table.get, values, itertools.repeat(missing))
    return np.fromiter(found, dtype=np.int64, count=len(rows))


def annotation_index(nusc: NuScenes) -> AnnotationIndex:
    rows = nusc.sample_annotation
    tokens = list(map(operator.itemgetter("token"), rows))
    row = dict(zip(tokens, range(len(tokens))))
    center = _floats(rows, "translation", 3)
    sample_row = dict(zip(map(operator.itemgetter("token"), nusc.sample), range(len(nusc.sample))))
    sample_time_s = 1e-6 * np.fromiter(map(operator.itemgetter("timestamp"), nusc.sample), dtype=float,
                                       count=len(nusc.sample))
    owner = _lookup(sample_row, rows, "sample_token")
    time_s = sample_time_s[owner]
    prev, nxt = _lookup(row, rows, "prev", -1), _lookup(row, rows, "next", -1)
    here = np.arange(len(rows))
    first, last = np.where(prev >= 0, prev, here), np.where(nxt >= 0, nxt, here)
    time_diff_s = time_s[last] - time_s[first]
    limit_s = np.where((prev >= 0) & (nxt >= 0), 2 * MAX_BOX_TIME_DIFF_S, MAX_BOX_TIME_DIFF_S)
    usable = ((prev >= 0) | (nxt >= 0)) & ~(time_diff_s > limit_s)
    with np.errstate(divide="ignore", invalid="ignore"):
        velocity = np.where(usable[:, None], (center[last] - center[first]) / time_diff_s[:, None], np.nan)
    attr_name = {a["token"]: a["name"] for a in nusc.attribute}
    code_of: dict[tuple[str, ...], int] = {}  # one attribute_motion call per distinct attribute list
    keys = [tuple(r["attribute_tokens"]) for r in rows]
    try:
        for key in set(keys):
            code_of[key] = int(attribute_motion((tuple(attr_name[a] for a in key),))[0])
    except KeyError as exc:
        raise StarVLMError(f"{nusc.dataroot}/{nusc.version}/attribute.json: no record with token {exc} (referred "
                           f"to by a sample_annotation)") from None
    sample_start = np.concatenate([[0], np.cumsum(np.bincount(owner, minlength=len(sample_row)))]).astype(np.int64)
    by_owner = np.argsort(owner, kind="stable").tolist()  # by sample; sorted by token within each one below
    by_sample = np.fromiter(itertools.chain.from_iterable(
        sorted(by_owner[a:b], key=tokens.__getitem__) for a, b in zip(sample_start[:-1].tolist(),
                                                                        sample_start[1:].tolist())),
        dtype=np.int64, count=len(tokens))
    index = AnnotationIndex(
        row=row, tokens=tokens, instance_tokens=list(map(operator.itemgetter("instance_token"), rows)),
        categories=list(map(operator.itemgetter("category_name"), rows)), sample_row=sample_row,
        sample_start=sample_start, by_sample=by_sample, center_global_m=center,
        size_wlh_m=_floats(rows, "size", 3), rotation_wxyz=_floats(rows, "rotation", 4),
        velocity_global_mps=velocity, attribute_motion=np.array([code_of[k] for k in keys], dtype=np.int8),
    )
    gc.freeze()  # per-dataroot state, like the tables (tables.open_nuscenes): full collections skip it
    return index


class Files:
    """File checks against one directory listing per folder."""

    def __init__(self, dataroot: str):
        self.dataroot = dataroot
        self.listing: dict[str, set[str]] = {}

    def exists(self, filename: str) -> bool:
        folder, _, name = filename.rpartition("/")  # nuScenes file names: relative, "/"-separated
        names = self.listing.get(folder)
        if names is None:
            try:
                with os.scandir(os.path.join(self.dataroot, folder)) as it:
                    names = {e.name for e in it if e.is_file()}
            except OSError:
                names = set()
            self.listing[folder] = names
        return name in names


class _Reject(Exception):
    """A fast check failed: the sample goes through load_keyframe to get its exact error."""


class _Skip(Exception):
    """A fast check failed whose SampleError is known without load_keyframe (a scene start's too few frames)."""

    def __init__(self, error: SampleError):
        super().__init__(str(error))
        self.error = error


def _size_ok(sd: dict) -> bool:
    return int(sd.get("width") or 0) > 0 and int(sd.get("height") or 0) > 0


def _intrinsic_ok(nusc: NuScenes, sd: dict, cache: dict[str, bool]) -> bool:
    """loader.camera_frame's intrinsic check, once per calibrated_sensor record."""
    token = sd["calibrated_sensor_token"]
    if token not in cache:
        intrinsic = np.asarray(token_records(nusc, "calibrated_sensor")[token].get("camera_intrinsic") or [], dtype=float)
        cache[token] = intrinsic.shape == (3, 3) and bool(np.isfinite(intrinsic).all()) and intrinsic[0, 0] > 0
    return cache[token]


def _can_velocity(dataroot: str, scene_name: str, t_us: int, source: str, files: dict) -> np.ndarray | None:
    """CAN bus ego velocity at t_us where the scene has the expansion (loader.ego_velocity's rule), else None."""
    if scene_name not in files:
        path = can_pose_path(dataroot, scene_name)
        files[scene_name] = path if path.is_file() else None
    path = files[scene_name]
    vel = None if path is None else can_velocity_at(*_can_stream(path), t_us)
    if vel is None and source == "can_bus":
        raise _Reject
    return vel


def _walk(sd_of: dict[str, dict], sd: dict, steps: int) -> dict:
    """The sample_data record `steps` prev links before `sd` (sd_of: tables.token_records of sample_data)."""
    for _ in range(steps):
        if not sd["prev"]:
            raise _Reject
        sd = sd_of[sd["prev"]]
    return sd


def _pose_pair(nusc: NuScenes, sd_of: dict[str, dict], sample: dict, cam: dict) -> tuple[dict, dict] | None:
    """loader.velocity_pose_pair, the other channels looked up only where the camera has no pair (rare)."""
    first = sd_of[cam["prev"]] if cam["prev"] else cam
    last = sd_of[cam["next"]] if cam["next"] else cam
    if int(last["timestamp"]) > int(first["timestamp"]):
        return first, last
    return velocity_pose_pair(nusc, sample, cam)


@dataclass
class Walked:
    """What `load_batch` read of the tables beyond the batch, so that the keyframe metadata (pipeline_run) needs no
    second walk: the camera frames of the keyframes the fast path loaded (None where the reference loader read
    the batch)."""

    cameras: CameraColumns | None = None  # (B * K,) keyframe b's K frames at rows b * K ..., oldest first


def _read(path: str) -> bytes:
    """The whole file (raw os calls: a third of `open(...).read()`'s time on a radar pcd of a few kB)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        parts = [os.read(fd, _READ_BYTES)]
        while len(parts[-1]) == _READ_BYTES:  # a file past one read: go on until the short (or empty) one
            parts.append(os.read(fd, _READ_BYTES))
    finally:
        os.close(fd)
    return parts[0] if len(parts) == 1 else b"".join(parts)


_READ_BYTES = 1 << 16  # a nuScenes radar pcd: ~6 kB (125 points of 43 bytes and the header)


def _pcd_layout(path: str, blob: bytes, cache: dict) -> tuple[np.dtype, int, int]:
    """(dtype, width, data offset) of a radar pcd. The header is parsed in full once per distinct header text
    with its WIDTH and POINTS values blanked out (they differ from file to file); otherwise only WIDTH is read."""
    end = blob.find(b"\nDATA ")
    end = blob.find(b"\n", end + 1) if end >= 0 else -1
    w0 = blob.find(b"\nWIDTH ", 0, end)
    p0 = blob.find(b"\nPOINTS ", 0, end)
    if end < 0 or w0 < 0 or p0 < 0:
        raise _Reject
    w1, p1 = blob.find(b"\n", w0 + 1), blob.find(b"\n", p0 + 1)
    key = (blob[:w0], blob[w1:p0], blob[p1:end + 1])  # WIDTH precedes POINTS in every nuScenes pcd
    dtype = cache.get(key)
    try:
        width = int(blob[w0 + 7:w1])
        if dtype is None:
            fields, offset = _header(path, blob)
            if offset != end + 1 or not p0 > w1:
                raise _Reject
            dtype = cache[key] = _dtype(path, fields)
    except (StarVLMError, ValueError):
        raise _Reject from None
    if width <= 0 or len(blob) - end - 1 < width * dtype.itemsize:
        raise _Reject
    return dtype, width, end + 1


def load_batch(nusc: NuScenes, pairs: list[tuple[dict, dict]], cfg: BenchConfig,
               index: AnnotationIndex | None = None, _files: Files | None = None,
               walked: Walked | None = None) -> tuple[KeyframeBatch, list[SkippedSample]]:
    """The KeyframeBatch of the usable (scene, sample) pairs, in order, and the skipped ones with their reasons.

    Same content as `batch_from_records([load_keyframe(...) ...])`. With calibration perturbations active the
    reference loader is used (stress runs are not the hot path). `walked`, if given, receives the camera frames
    of the keyframes (`Walked.cameras`) where the fast path loaded them (not where the reference loader read them).
    """
    if cfg.perturbation.active:
        records, skipped = [], []
        for scene, sample in pairs:
            try:
                records.append(load_keyframe(nusc, scene, sample, cfg))
            except SampleError as exc:
                skipped.append(SkippedSample.of(sample["token"], exc))
        return batch_from_records(records), skipped
    index = annotation_index(nusc) if index is None else index
    files, headers, root = _files or Files(nusc.dataroot), {}, nusc.dataroot
    prefix = os.path.join(root, "")  # prefix + a (relative) table file name = os.path.join(root, name)
    cam_ch, radar_ch, k, stride = cfg.projection.camera_channel, cfg.radar.channel, cfg.frames.count, cfg.frames.stride
    wanted = index.category_mask(tuple(cfg.anno.category_prefixes))
    sd_of, pose_of = token_records(nusc, "sample_data"), token_records(nusc, "ego_pose")
    kf, skipped, rejected = [], [], []
    pose_tokens: dict[str, int] = {}
    calib_tokens: dict[str, int] = {}
    sweeps, blobs, anns, frame_rows = [], [], [], []
    can_files: dict[str, Path | None] = {}
    intrinsic_ok: dict[str, bool] = {}
    exists, sample_row, max_sweeps, skip_start = files.exists, index.sample_row, cfg.radar.sweeps, (
        cfg.frames.at_scene_start == "skip")
    poses_only, auto_ego = cfg.ego.source == "poses", cfg.ego.source == "auto"
    pose, calib = pose_tokens.setdefault, calib_tokens.setdefault  # token -> its row, new tokens appended

    for scene, sample in pairs:
        try:
            data = sample["data"]
            if cam_ch not in data or radar_ch not in data:
                raise _Reject
            cam = sd_of[data[cam_ch]]
            if not exists(cam["filename"]) or not _size_ok(cam):
                raise _Reject
            frames = [cam]
            for _ in range(k - 1):  # the temporal frames: prev links exist and their images too
                try:
                    frame = _walk(sd_of, frames[-1], stride)
                except _Reject:
                    if not skip_start:
                        break
                    # load_keyframe's error, once the keyframe camera passed its checks (camera_frame)
                    if _intrinsic_ok(nusc, cam, intrinsic_ok) and cam["ego_pose_token"] in pose_of:
                        raise _Skip(too_few_frames(nusc, cam["token"], len(frames), k, stride)) from None
                    raise
                if not (exists(frame["filename"]) and _size_ok(frame) and _intrinsic_ok(nusc, frame, intrinsic_ok)):
                    raise _Reject
                frames.append(frame)
            pair = _pose_pair(nusc, sd_of, sample, cam)
            prev, nxt = (cam, cam) if pair is None else pair  # no pair: equal times give NaN velocities
            chain, token = [], data[radar_ch]
            while token and len(chain) < max_sweeps:
                sd = sd_of[token]
                path = prefix + sd["filename"]
                try:
                    blob = _read(path)
                except OSError:
                    raise _Reject from None
                chain.append((sd, blob, _pcd_layout(path, blob, headers)))
                token = sd["prev"]
            can = None if poses_only or (auto_ego and can_files.get(scene["name"], 0) is None) else _can_velocity(
                root, scene["name"], int(cam["timestamp"]), cfg.ego.source, can_files)  # (a scene without CAN)
            if not _intrinsic_ok(nusc, cam, intrinsic_ok):
                raise _Reject
            ann_sample = sample_row[sample["token"]]  # its rows: the devkit's sample["anns"]
        except (_Reject, KeyError):
            rejected.append((scene, sample))
            continue
        except _Skip as skip:
            skipped.append(SkippedSample.of(sample["token"], skip.error))
            continue
        b = len(kf)
        kf.append((scene, sample, cam, calib(cam["calibrated_sensor_token"], len(calib_tokens)),
                   pose(cam["ego_pose_token"], len(pose_tokens)), prev["timestamp"],
                   pose(prev["ego_pose_token"], len(pose_tokens)), nxt["timestamp"],
                   pose(nxt["ego_pose_token"], len(pose_tokens)), can))
        for i, (sd, blob, layout) in enumerate(chain):
            sweeps.append((b, i, sd["token"], calib(sd["calibrated_sensor_token"], len(calib_tokens)),
                           pose(sd["ego_pose_token"], len(pose_tokens))))
            blobs.append((blob, layout))
        anns.append(ann_sample)
        # loader.temporal_tokens' chain, oldest first: the oldest frame repeated at a scene start ("repeat")
        for frame in [frames[-1]] * (k - len(frames)) + frames[::-1]:  # read while the records are in cache
            frame_rows.append((frame["token"], frame["filename"], frame["timestamp"], frame["width"],
                               frame["height"], calib(frame["calibrated_sensor_token"], len(calib_tokens)),
                               pose(frame["ego_pose_token"], len(pose_tokens))))
    for scene, sample in rejected:
        _reference_reject(nusc, scene, sample, cfg, skipped)
    decoded, bad = _decode(blobs, cfg.radar.filter)
    order = {p[1]["token"]: i for i, p in enumerate(pairs)}
    if len(bad):  # a NaN inside a cloud: those samples go through the reference loader, the rest is rebuilt
        bad_samples = {kf[sweeps[s][0]][1]["token"] for s in bad}
        batch, _ = load_batch(nusc, [kf_[:2] for kf_ in kf if kf_[1]["token"] not in bad_samples], cfg, index, files,
                              walked)
        for scene, sample, *_rest in kf:
            if sample["token"] in bad_samples:
                _reference_reject(nusc, scene, sample, cfg, skipped)
    elif not kf:
        batch = batch_from_records([])
    else:
        batch, cameras = _assemble(nusc, kf, sweeps, decoded, _annotation_rows(index, anns, wanted), index,
                                   list(pose_tokens), list(calib_tokens), frame_rows)
        if walked is not None:
            walked.cameras = cameras
    return batch, sorted(skipped, key=lambda s: order[s.sample_token])


def iter_batches(nusc: NuScenes, pairs: list[tuple[dict, dict]], cfg: BenchConfig, size: int = 48,
                 index: AnnotationIndex | None = None) -> Iterator[tuple[KeyframeBatch, list[SkippedSample]]]:
    """`load_batch` over consecutive chunks of `size` pairs, sharing the annotation index and folder listings.

    Every step works row by row, so the chunk size changes the time, never the numbers (CPU per keyframe on the
    34k-keyframe table set, bench_pipeline.py: 1.5x at 16 keyframes per batch, 1.1x at 64, 1.0x from 128 on).
    """
    if size < 1:
        raise ValueError(f"batch size must be >= 1, got {size}")
    index = annotation_index(nusc) if index is None else index
    files = Files(nusc.dataroot)
    for start in range(0, len(pairs), size):
        yield load_batch(nusc, pairs[start:start + size], cfg, index, files)


def _reference_reject(nusc: NuScenes, scene: dict, sample: dict, cfg: BenchConfig, skipped: list) -> None:
    try:
        load_keyframe(nusc, scene, sample, cfg)
    except SampleError as exc:
        skipped.append(SkippedSample.of(sample["token"], exc))
        return
    raise StarVLMError(f"sample {sample['token']}: the batch loader rejected it but load_keyframe reads it; "
                       f"please report this disagreement")


def _decode(blobs: list, radar_filter: str) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """((points (P, 18), pcd_row (P,), sweep (P,)) of every sweep, radar filter applied; bad sweeps).

    Bad: a non-finite value in a cloud that is not an empty sweep (NaN first point, the nuScenes marker)."""
    widths = np.array([layout[1] for _, layout in blobs], dtype=np.int64)
    empty = np.zeros(len(blobs), dtype=bool)
    columns = np.empty((len(RADAR_COLUMNS), int(widths.sum())))  # field by field: each copy a contiguous row
    starts = np.concatenate([[0], np.cumsum(widths)])
    layouts = [layout for _, layout in blobs]
    groups = [[s for s, layout in enumerate(layouts) if layout[0] == d] for d in {layout[0] for layout in layouts}]
    for members in groups:  # normally a single header layout for the whole export
        dtype = layouts[members[0]][0]
        joined = b"".join(blobs[s][0][layouts[s][2]:layouts[s][2] + layouts[s][1] * dtype.itemsize] for s in members)
        rec = np.frombuffer(joined, dtype=dtype)
        rows = slice(None) if len(groups) == 1 else np.concatenate([np.arange(starts[s], starts[s + 1])
                                                                    for s in members])
        for c, name in enumerate(RADAR_COLUMNS):
            columns[c, rows] = rec[name]
    points = columns.T  # (P, 18)
    first = points[starts[:-1][widths > 0]]
    empty[widths > 0] = np.isnan(first).any(axis=1)  # the nuScenes empty-sweep marker
    sweep = np.repeat(np.arange(len(blobs)), widths)
    pcd_row = np.arange(len(points)) - starts[sweep]
    bad = np.unique(sweep[~np.isfinite(columns).all(axis=0) & ~empty[sweep]])
    invalid_ok, dyn_ok, ambig_ok = RADAR_FILTERS[radar_filter]
    keep = (~empty[sweep] & np.isin(points[:, COL["invalid_state"]], invalid_ok)
            & np.isin(points[:, COL["dyn_prop"]], dyn_ok) & np.isin(points[:, COL["ambig_state"]], ambig_ok))
    return (points[keep], pcd_row[keep], sweep[keep]), bad


def _annotation_rows(index: AnnotationIndex, samples: list[int], wanted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows, owner keyframe) of the wanted annotations of each keyframe's sample, by keyframe, then by token."""
    start, stop = index.sample_start[samples], index.sample_start[np.asarray(samples, dtype=np.int64) + 1]
    owner = np.repeat(np.arange(len(samples), dtype=np.int64), stop - start)
    rows = index.by_sample[np.arange(len(owner)) - np.repeat(np.cumsum(stop - start) - (stop - start) - start,
                                                             stop - start)]
    keep = wanted[rows]
    return rows[keep], owner[keep]


def _invert_rigid(m: np.ndarray) -> np.ndarray:
    out = np.zeros_like(m)
    rot_t = m[:, :3, :3].transpose(0, 2, 1)
    out[:, :3, :3] = rot_t
    out[:, :3, 3] = -(rot_t @ m[:, :3, 3:4])[..., 0]
    out[:, 3, 3] = 1.0
    return out


def _assemble(nusc, kf, sweeps, decoded, anns, index, pose_list, calib_list,
              frame_rows) -> tuple[KeyframeBatch, CameraColumns]:
    poses = records_of(nusc, "ego_pose", pose_list, "a sample_data")
    calibs = records_of(nusc, "calibrated_sensor", calib_list, "a sample_data")
    pose_m = transform_matrices(_floats(poses, "translation", 3), _floats(poses, "rotation", 4))
    calib_m = transform_matrices(_floats(calibs, "translation", 3), _floats(calibs, "rotation", 4))
    _, samples, cams, cam_calib, cam_pose, t_prev, prev_pose, t_next, next_pose, can = (list(c) for c in zip(*kf))
    frame_tokens, frame_files, frame_times, frame_widths, frame_heights, frame_calib, frame_pose = (
        list(c) for c in zip(*frame_rows))
    camera_calibs = sorted(set(cam_calib).union(frame_calib))  # a few per batch: each intrinsic converted once
    intrinsic_of = np.zeros((len(calibs), 3, 3))
    intrinsic_of[camera_calibs] = np.array([calibs[c]["camera_intrinsic"] for c in camera_calibs],
                                           dtype=float).reshape(-1, 3, 3)
    intrinsic = intrinsic_of[cam_calib]
    ego_from_camera, global_from_ego = calib_m[cam_calib], pose_m[cam_pose]
    camera_from_global = _invert_rigid(ego_from_camera) @ _invert_rigid(global_from_ego)
    cam_offset = np.concatenate([ego_from_camera[:, :3, 3], np.ones((len(kf), 1))], axis=1)[..., None]  # (B, 4, 1)
    dt_s = 1e-6 * (np.array(t_next, dtype=float) - np.array(t_prev, dtype=float))
    dt_s[dt_s <= 0] = np.nan  # no pose pair (loader.velocity_pose_pair): velocities unknown
    first, last = pose_m[prev_pose], pose_m[next_pose]
    v_ego_global = (last[:, :3, 3] - first[:, :3, 3]) / dt_s[:, None]
    v_cam_global = ((last @ cam_offset)[:, :3, 0] - (first @ cam_offset)[:, :3, 0]) / dt_s[:, None]
    v_ego = (global_from_ego[:, :3, :3].transpose(0, 2, 1) @ v_ego_global[..., None])[..., 0]
    if any(v is not None for v in can):
        v_ego = np.array([v_ego[b] if v is None else v for b, v in enumerate(can)]).reshape(-1, 3)
    sources = tuple("poses" if v is None else "can_bus" for v in can)
    sweep_kf, sweep_index, sweep_tokens, sweep_calib, sweep_pose = (list(c) for c in zip(*sweeps)) if sweeps else [[]] * 5
    global_from_radar = pose_m[sweep_pose] @ calib_m[sweep_calib]
    sweep_kf = np.array(sweep_kf, dtype=np.int64)
    points, pcd_row, point_sweep = decoded
    rows, ann_keyframe = anns
    prefix = os.path.join(nusc.dataroot, "")  # prefix + a (relative) table file name = os.path.join(root, name)
    cameras = CameraColumns(  # CameraColumns.of of the frames, from the poses and calibrations converted above
        tuple(frame_tokens), tuple(map(prefix.__add__, frame_files)), np.array(frame_times, dtype=np.int64),
        np.stack([np.array(frame_widths, dtype=np.int64), np.array(frame_heights, dtype=np.int64)], axis=1),
        intrinsic_of[frame_calib], calib_m[frame_calib], pose_m[frame_pose])
    return KeyframeBatch(
        sample_tokens=tuple(s["token"] for s in samples),
        camera_tokens=tuple(c["token"] for c in cams),
        intrinsic=intrinsic,
        image_size_px=np.array([(c["width"], c["height"]) for c in cams], dtype=float).reshape(-1, 2),
        camera_from_global=camera_from_global,
        camera_position_global_m=(global_from_ego @ cam_offset)[:, :3, 0],
        camera_velocity_global_mps=v_cam_global,
        ego_velocity_ego_mps=v_ego,
        ego_velocity_source=sources,
        sweep_tokens=tuple(sweep_tokens),
        sweep_keyframe=sweep_kf,
        sweep_index=np.array(sweep_index, dtype=np.int64),
        camera_from_radar=(camera_from_global[sweep_kf] @ global_from_radar).reshape(-1, 4, 4),
        points=points, pcd_row=pcd_row.astype(np.int64), point_sweep=point_sweep.astype(np.int64),
        ann_tokens=tuple(map(index.tokens.__getitem__, rows.tolist())),
        ann_keyframe=ann_keyframe,
        ann_center_global_m=index.center_global_m[rows], ann_size_wlh_m=index.size_wlh_m[rows],
        ann_rotation_global=rotation_matrices(index.rotation_wxyz[rows]),
        ann_velocity_global_mps=index.velocity_global_mps[rows],
        ann_attribute_motion=index.attribute_motion[rows],
    ), cameras
