"""Collect the samples of every catalogue statistic from one dataroot, through the pipeline's own code.

Loading (`iter_keyframes`), the radar filter (`read_radar_pcd`), projection + occlusion filter + radar labels
(`radar_queries`), box projection + IoU filter + anno labels (`anno_queries`), ego label (`ego_label`) and the QA
rounding (`round_velocity`) are the functions `star-vlm bench` uses; nothing here reads simulator truth, so the same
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
from star_vlm.config import BenchConfig
from star_vlm.data.loader import SkippedSample, camera_frame_pose, iter_keyframes
from star_vlm.data.pcd import COL, read_radar_pcd
from star_vlm.data.records import KeyframeRecord
from star_vlm.data.tables import get_record, open_nuscenes
from star_vlm.errors import StarVLMError
from star_vlm.labels import MOVING, STATIC, UNKNOWN, radial_velocity_radar_mps
from star_vlm.pipeline import anno_queries, ego_label, radar_queries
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


def _keyframe_samples(nusc, record: KeyframeRecord, cfg: BenchConfig, acc: dict[str, list]) -> FrameView:
    raw = sum(len(read_radar_pcd(s.path, "all")[0]) for s in record.sweeps)
    points = np.concatenate([s.points for s in record.sweeps]) if record.sweeps else np.zeros((0, len(COL)))
    q = radar_queries(record, cfg)
    a = anno_queries(record, cfg)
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
    acc["labels.anno_motion"].append([MOTION_NAMES[int(m)] for m in a.motion[a.selected]])
    acc["ego.speed_mps"].append([ego_label(record)])
    acc["ego.yaw_rate_degps"].append([yaw_rate_degps(nusc, record.camera.token)])
    ann = record.annotations
    acc["annotations.category"].append(list(ann.categories))
    acc["annotations.attribute"].append([next((n for n in names if n in MOTION_ATTRIBUTES), "none")
                                         for names in ann.attributes])
    acc["annotations.distance_m"].append(a.distance_m)
    tasks = cfg.prompt.tasks
    radar_motion = q.labels.motion[q.kept]
    if "radar" in cfg.prompt.sources:
        if "motion" in tasks:
            acc["qa.radar.motion"].append([MOTION_NAMES[int(m)] for m in radar_motion if m != UNKNOWN])
        if "radial_velocity" in tasks:
            acc["qa.radar.radial_velocity_mps"].append([round_velocity(v) for v in q.labels.radial_velocity_mps[q.kept]])
    if "anno" in cfg.prompt.sources:
        motion, radial = a.motion[a.selected], a.radial_velocity_mps[a.selected]
        if "motion" in tasks:
            acc["qa.anno.motion"].append([MOTION_NAMES[int(m)] for m in motion if m != UNKNOWN])
        if "radial_velocity" in tasks:
            acc["qa.anno.radial_velocity_mps"].append([round_velocity(v) for v in radial[np.isfinite(radial)]])
    if "ego_velocity" in tasks:
        acc["qa.ego.ego_velocity_mps"].append([round_velocity(ego_label(record))])
    return FrameView(record.camera.path, q.projected.uv_px, q.projected.depth_m, q.kept)


def collect_samples(dataroot: str | Path, version: str, cfg: BenchConfig = BenchConfig(),
                    progress: bool = True, label: str = "") -> DatasetSamples:
    """Samples of every statistic over every usable keyframe of DATAROOT/VERSION."""
    nusc = open_nuscenes(dataroot, version)
    acc: dict[str, list] = defaultdict(list)
    skipped: list[SkippedSample] = []
    frame = None
    used = 0
    items = iter_keyframes(nusc, cfg)
    for item in tqdm(items, total=len(nusc.sample), desc=f"compare {label or version}", disable=not progress,
                     file=sys.stderr, dynamic_ncols=True):
        if isinstance(item, SkippedSample):
            skipped.append(item)
            continue
        view = _keyframe_samples(nusc, item, cfg, acc)
        frame = view if frame is None or (len(view.kept) > len(frame.kept) and used < 8) else frame
        used += 1
    if used == 0:
        first = skipped[0].reason if skipped else "the dataset has no samples"
        raise StarVLMError(f"{Path(dataroot) / version}: no usable keyframe ({len(skipped)} skipped; first: {first})")
    samples = {}
    for stat in STATISTICS:
        parts = [np.asarray(p) for p in acc.get(stat.name, [])]
        if stat.kind == "numeric":
            values = np.concatenate([p.astype(np.float64) for p in parts]) if parts else np.zeros(0)
            samples[stat.name] = values[np.isfinite(values)]
        else:
            samples[stat.name] = np.concatenate([p.astype(str) for p in parts]) if parts else np.zeros(0, dtype="<U1")
    return DatasetSamples(str(dataroot), version, samples, used, tuple(skipped), frame)
