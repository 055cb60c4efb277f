"""Collect the samples of every catalogue statistic from one dataroot, through the pipeline's own code.

Loading (`iter_batches`, the batched loader), projection + occlusion filter + radar labels (`radar_queries_batch`),
box projection + IoU filter + anno labels (`anno_queries_batch`), ego label (`ego_labels_batch`) and the QA
rounding (`round_velocity`) are the functions `star-vlm bench` uses; raw radar-file statistics read the keyframe
pcds with `read_radar_pcd` (`radar_files.py`); nothing here reads simulator truth, so the same
code runs on real nuScenes and on simulated exports.
"""
from __future__ import annotations

import sys
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from star_vlm.compare.catalogue import STATISTICS
from star_vlm.compare.radar_files import keyframe_pcd_paths, loose_pcd_files, radar_file_samples, read_size_list
from star_vlm.config import BenchConfig
from star_vlm.data.batch import KeyframeBatch
from star_vlm.data.batch_loader import iter_batches
from star_vlm.data.loader import SkippedSample, camera_frame_pose, ordered_samples
from star_vlm.data.pcd import COL, read_radar_pcd
from star_vlm.data.tables import get_record, open_nuscenes
from star_vlm.errors import StarVLMError
from star_vlm.labels import MOVING, STATIC, UNKNOWN, radial_velocity_radar_mps
from star_vlm.pipeline import anno_queries_batch, ego_labels_batch, radar_queries_batch
from star_vlm.qa.templates import round_velocity

MOTION_NAMES = {MOVING: "moving", STATIC: "static", UNKNOWN: "unknown"}
MOTION_ATTRIBUTES = ("vehicle.moving", "vehicle.stopped", "vehicle.parked", "pedestrian.moving",
                     "pedestrian.standing", "pedestrian.sitting_lying_down")


@dataclass(frozen=True)
class FrameView:
    """One keyframe's image with its projected radar points, for the report figure."""

    image_path: str
    uv_px: np.ndarray  # (N, 2) original pixels
    depth_m: np.ndarray  # (N,)
    kept: np.ndarray  # (N,) bool: occlusion filter verdict


@dataclass(frozen=True)
class DatasetSamples:
    """Samples of every statistic (numeric: float64; categorical: str) and what they came from."""

    dataroot: str
    version: str
    samples: dict[str, np.ndarray]
    keyframes_used: int
    skipped: tuple[SkippedSample, ...]
    frame: FrameView | None

    def save(self, path: Path) -> None:
        """All samples as one .npz (categorical samples as unicode arrays; no pickles)."""
        np.savez_compressed(path, **{name: values for name, values in self.samples.items()})


def load_samples(path: str | Path) -> dict[str, np.ndarray]:
    """Samples written by `DatasetSamples.save`; StarVLMError naming the file if absent or incomplete."""
    path = Path(path)
    if not path.is_file():
        raise StarVLMError(f"{path}: samples file not found")
    with np.load(path, allow_pickle=False) as data:
        out = {name: data[name] for name in data.files}
    missing = [s.name for s in STATISTICS if s.name not in out]
    if missing:
        raise StarVLMError(f"{path}: samples of statistics {missing} missing")
    return out


def _yaw_rad(matrix: np.ndarray) -> float:
    return float(np.arctan2(matrix[1, 0], matrix[0, 0]))


def yaw_rate_degps(nusc, camera_token: str) -> float:
    """Ego yaw rate at a camera frame from the ego poses of its prev and next sample_data (centred), deg/s."""
    sd = get_record(nusc, "sample_data", camera_token, "the keyframe")
    here = camera_frame_pose(nusc, camera_token)
    first = camera_frame_pose(nusc, sd["prev"]) if sd["prev"] else here
    last = camera_frame_pose(nusc, sd["next"]) if sd["next"] else here
    dt_s = 1e-6 * (last[0] - first[0])
    if dt_s <= 0:
        return float("nan")
    dyaw = (_yaw_rad(last[1]) - _yaw_rad(first[1]) + np.pi) % (2 * np.pi) - np.pi
    return float(np.degrees(dyaw / dt_s))


def _batch_samples(nusc, batch: KeyframeBatch, cfg: BenchConfig, acc: dict[str, list]) -> list[FrameView]:
    """Append the samples of every keyframe of `batch`; the keyframes' frame views, in order."""
    q_all, a_all = radar_queries_batch(batch, cfg), anno_queries_batch(batch, cfg)
    ego = ego_labels_batch(batch)
    sweep_bounds = np.searchsorted(batch.sweep_keyframe, np.arange(len(batch) + 1))
    point_bounds = np.searchsorted(batch.point_sweep, sweep_bounds)
    tasks = cfg.prompt.tasks
    views = []
    for b in range(len(batch)):
        sweep_files = [Path(nusc.dataroot) / nusc.get("sample_data", t)["filename"]
                       for t in batch.sweep_tokens[sweep_bounds[b]:sweep_bounds[b + 1]]]
        raw = sum(len(read_radar_pcd(f, "all")[0]) for f in sweep_files)
        points = batch.points[point_bounds[b]:point_bounds[b + 1]]
        q, a = q_all.keyframe_queries(b), a_all.keyframe_queries(b)
        selected = a.selected
        xy = points[:, [COL["x"], COL["y"]]]
        acc["radar.points_raw_per_keyframe_count"].append([raw])
        acc["radar.points_filtered_per_keyframe_count"].append([len(points)])
        acc["radar.points_in_image_per_keyframe_count"].append([len(q.kept)])
        acc["radar.points_unoccluded_per_keyframe_count"].append([int(q.kept.sum())])
        acc["radar.range_m"].append(np.hypot(xy[:, 0], xy[:, 1]))
        acc["radar.azimuth_deg"].append(np.degrees(np.arctan2(xy[:, 1], xy[:, 0])))
        acc["radar.rcs_dbsm"].append(points[:, COL["rcs"]])
        acc["radar.radial_velocity_mps"].append(radial_velocity_radar_mps(xy, points[:, [COL["vx"], COL["vy"]]]))
        acc["radar.radial_velocity_comp_mps"].append(
            radial_velocity_radar_mps(xy, points[:, [COL["vx_comp"], COL["vy_comp"]]]))
        acc["radar.dyn_prop"].append(points[:, COL["dyn_prop"]].astype(int).astype(str))
        acc["radar.in_image_depth_m"].append(q.projected.depth_m)
        acc["labels.radar_motion"].append([MOTION_NAMES[int(m)] for m in q.labels.motion])
        acc["labels.anno_motion"].append([MOTION_NAMES[int(m)] for m in a.motion[selected]])
        acc["ego.speed_mps"].append([ego[b]])
        acc["ego.yaw_rate_degps"].append([yaw_rate_degps(nusc, batch.camera_tokens[b])])
        anns = [nusc.get("sample_annotation", t) for t in batch.ann_tokens[a_all.offsets[b]:a_all.offsets[b + 1]]]
        acc["annotations.category"].append([ann["category_name"] for ann in anns])
        acc["annotations.attribute"].append([_motion_attribute(nusc, ann) for ann in anns])
        acc["annotations.distance_m"].append(a.distance_m)
        radar_motion = q.labels.motion[q.kept]
        if "radar" in cfg.prompt.sources:
            if "motion" in tasks:
                acc["qa.radar.motion"].append([MOTION_NAMES[int(m)] for m in radar_motion if m != UNKNOWN])
            if "radial_velocity" in tasks:
                acc["qa.radar.radial_velocity_mps"].append(
                    [round_velocity(v) for v in q.labels.radial_velocity_mps[q.kept]])
        if "anno" in cfg.prompt.sources:
            motion, radial = a.motion[selected], a.radial_velocity_mps[selected]
            if "motion" in tasks:
                acc["qa.anno.motion"].append([MOTION_NAMES[int(m)] for m in motion if m != UNKNOWN])
            if "radial_velocity" in tasks:
                acc["qa.anno.radial_velocity_mps"].append([round_velocity(v) for v in radial[np.isfinite(radial)]])
        if "ego_velocity" in tasks:
            acc["qa.ego.ego_velocity_mps"].append([round_velocity(ego[b])])
        camera = nusc.get("sample_data", batch.camera_tokens[b])
        views.append(FrameView(str(Path(nusc.dataroot) / camera["filename"]), q.projected.uv_px,
                               q.projected.depth_m, q.kept))
    return views


def _motion_attribute(nusc, ann: dict) -> str:
    names = [nusc.get("attribute", t)["name"] for t in ann["attribute_tokens"]]
    return next((n for n in names if n in MOTION_ATTRIBUTES), "none")


def _finish(acc: dict[str, list]) -> dict[str, np.ndarray]:
    samples = {}
    for stat in STATISTICS:
        if stat.name in acc and not isinstance(acc[stat.name], list):  # already one array (radar-file samples)
            values = acc[stat.name]
            samples[stat.name] = values[np.isfinite(values)] if stat.kind == "numeric" else values.astype(str)
            continue
        parts = [np.asarray(p) for p in acc.get(stat.name, [])]
        if stat.kind == "numeric":
            values = np.concatenate([p.astype(np.float64) for p in parts]) if parts else np.zeros(0)
            samples[stat.name] = values[np.isfinite(values)]
        else:
            samples[stat.name] = np.concatenate([p.astype(str) for p in parts]) if parts else np.zeros(0, dtype="<U1")
    return samples


def collect_samples(dataroot: str | Path, version: str, cfg: BenchConfig = BenchConfig(),
                    progress: bool = True, label: str = "") -> DatasetSamples:
    """Samples of every statistic over every usable keyframe of DATAROOT/VERSION (the batched pipeline path)."""
    nusc = open_nuscenes(dataroot, version)
    acc: dict[str, list] = defaultdict(list)
    skipped: list[SkippedSample] = []
    frame = None
    used = 0
    pairs = ordered_samples(nusc)
    bar = tqdm(total=len(pairs), desc=f"compare {label or version}", disable=not progress, file=sys.stderr,
               dynamic_ncols=True)
    for batch, batch_skipped in iter_batches(nusc, pairs, cfg):
        skipped += batch_skipped
        for view in _batch_samples(nusc, batch, cfg, acc):
            frame = view if frame is None or (len(view.kept) > len(frame.kept) and used < 8) else frame
            used += 1
        bar.update(len(batch) + len(batch_skipped))
    bar.close()
    if used == 0:
        first = skipped[0].reason if skipped else "the dataset has no samples"
        raise StarVLMError(f"{Path(dataroot) / version}: no usable keyframe ({len(skipped)} skipped; first: {first})")
    acc.update(radar_file_samples(keyframe_pcd_paths(nusc, cfg.radar.channel)))
    return DatasetSamples(str(dataroot), version, _finish(acc), used, tuple(skipped), frame)


def collect_loose_samples(folder: str | Path, size_list: str | Path | None, channel: str) -> DatasetSamples:
    """Samples of the radar-file statistics from loose pcds under FOLDER (every point, every channel) and, if
    given, the keyframe counts of `channel` from SIZE_LIST; every other statistic has no sample. The frame is the
    first `*CAM_FRONT*.jpg` under FOLDER (without radar points: loose files carry no calibration)."""
    paths = loose_pcd_files(folder)
    counts = read_size_list(size_list, channel) if size_list is not None else None
    acc: dict = radar_file_samples(paths, counts)
    image = next(iter(sorted(Path(folder).rglob("*CAM_FRONT__*.jpg"))), None)
    frame = None if image is None else FrameView(str(image), np.zeros((0, 2)), np.zeros(0), np.zeros(0, bool))
    return DatasetSamples(str(folder), "loose-pcd", _finish(acc), len(paths), (), frame)
