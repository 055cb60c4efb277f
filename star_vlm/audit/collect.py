"""Run the pipeline once on a simulated dataroot (the batched path, `star_vlm.pipeline_run.run_pipeline`, exactly as
`star-vlm bench` does) and line its outputs up with truth; score every registered radar filter on the same points.

The pipeline steps are called, never re-implemented: loading, projection, the configured occlusion filter, the
radar, anno and ego labels all come from the `PipelineRun`; the other filters run through the registry
(`star_vlm.filters.apply_filter`) on the run's own `FilterInputs`. Truth comes only from DATAROOT/truth.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from star_vlm.audit.projection_error import TruePixels, true_pixels_batch
from star_vlm.audit.shared_lidar import SharedLidarSource
from star_vlm.audit.truth import (
    AnnotationMotion, EgoMotion, RadarTruth, anno_radial_velocity_truth_mps, camera_velocity_global_mps,
    radar_truth_path, read_annotation_motion, read_ego_motion, read_radar_truth, truth_root,
)
from star_vlm.config import BenchConfig
from star_vlm.data.lidar import LIDAR_CHANNEL, LidarSource
from star_vlm.data.loader import SkippedSample
from star_vlm.data.tables import open_nuscenes
from star_vlm.errors import StarVLMError
from star_vlm.filters import FILTERS, FilterInputs, apply_filter, get_filter
from star_vlm.labels import query_points_global_m, radial_velocity_camera_mps
from star_vlm.pipeline_run import PipelineRun, run_pipeline


@dataclass(frozen=True)
class RadarPoints:
    """Projected radar points of every audited keyframe (all their sweeps), pipeline outputs beside truth."""

    keyframe: np.ndarray  # (N,) int64 owner keyframe, non-decreasing
    uv_px: np.ndarray  # (N, 2) pipeline projection of the pcd point (z = 0), original image pixels
    depth_m: np.ndarray  # (N,) camera-frame depth of that projection
    range_m: np.ndarray  # (N,) radar range (x-y plane of the radar)
    kept: np.ndarray  # (N,) bool: kept by the configured filter (what the bench writes)
    label_radial_velocity_mps: np.ndarray  # (N,) pipeline label, radar frame
    label_motion: np.ndarray  # (N,) int8 pipeline motion code (1 moving, 0 static, -1 unknown)
    truth_radial_velocity_mps: np.ndarray  # (N,) relative to the radar
    truth_moving: np.ndarray  # (N,) bool
    truth_visible: np.ndarray  # (N,) bool, in the frame named by the truth's camera_token
    truth_kind: np.ndarray  # (N,) uint8
    truth_refers_to_keyframe: np.ndarray  # (N,) bool: truth camera_token is this keyframe's camera
    pixels: TruePixels  # true pixels of the scatterers, (N,) rows

    def __len__(self) -> int:
        return len(self.depth_m)


@dataclass(frozen=True)
class AnnoRows:
    """Boxes the bench queries that have a finite devkit box velocity, one row per box, all keyframes."""

    label_radial_velocity_mps: np.ndarray  # (M,) pipeline label (devkit box_velocity, pose-difference camera v)
    label_box_only_mps: np.ndarray  # (M,) same label with the TRUE camera velocity (isolates box_velocity error)
    truth_radial_velocity_mps: np.ndarray  # (M,)
    label_motion: np.ndarray  # (M,) int8
    truth_moving: np.ndarray  # (M,) bool
    box_velocity_error_mps: np.ndarray  # (M,) |devkit box_velocity - truth velocity|, global xy plane


@dataclass(frozen=True)
class FilterVerdicts:
    """Every scored filter's keep mask on the same points, its compute time, and whether the data has lidar."""

    kept: dict[str, np.ndarray]  # name -> (N,) bool
    seconds: dict[str, float]  # name -> wall time of its keep mask (lidar loading counted in the first user)
    lidar_keyframes: int  # audited keyframes whose sample has a LIDAR_TOP record


@dataclass(frozen=True)
class AuditData:
    """Everything the audit metrics are computed from."""

    radar: RadarPoints
    anno: AnnoRows
    ego_label_speed_mps: np.ndarray  # (K,) pipeline ego label per keyframe
    ego_truth_speed_mps: np.ndarray  # (K,) ego_motion.json speed at the keyframe camera
    skipped: list[SkippedSample]  # samples the loader could not use, with the reason
    boxes_without_velocity: int  # devkit box_velocity NaN (a box with no neighbouring annotation)
    filters: FilterVerdicts
    keyframes: int


def _truth_rows(truth: RadarTruth, rows: np.ndarray) -> RadarTruth:
    if len(rows) and rows.max() >= len(truth):
        raise StarVLMError(f"{truth.path}: has {len(truth)} rows, the pcd has row {int(rows.max())}")
    return RadarTruth(truth.path, truth.position_radar_m[rows], truth.radial_velocity_mps[rows],
                      truth.radial_velocity_comp_mps[rows], truth.kind[rows], truth.instance_token[rows],
                      truth.moving[rows], truth.visible[rows], truth.camera_token)


def filter_inputs(run: PipelineRun, lidar: LidarSource | None) -> FilterInputs:
    """The `FilterInputs` of a run's projected radar points (the same the pipeline's filter saw, scene by scene)."""
    batch, proj = run.batch, run.radar.projected
    sweep_start = np.searchsorted(batch.sweep_keyframe, np.arange(len(batch) + 1))
    point_sweep = sweep_start[run.radar.keyframe] + proj.sweep_index
    return FilterInputs(batch, proj.uv_px, proj.depth_m, run.radar.keyframe, proj.points, point_sweep, lidar)


def radar_points(run: PipelineRun, inputs: FilterInputs, nusc, dataroot: Path,
                 anno_truth: dict[str, AnnotationMotion]) -> RadarPoints:
    """Truth rows of every projected point (read once per sweep file) beside the pipeline's outputs."""
    batch, proj = run.batch, run.radar.projected
    n = len(proj.depth_m)
    position, instance = np.zeros((n, 3)), np.full(n, "", dtype=object)
    truth_v, moving, visible = np.zeros(n), np.zeros(n, bool), np.zeros(n, bool)
    kind, refers = np.zeros(n, np.uint8), np.zeros(n, bool)
    sweep_us = np.zeros(len(batch.sweep_tokens), np.int64)
    order = np.argsort(inputs.point_sweep, kind="stable")
    bounds = np.searchsorted(inputs.point_sweep[order], np.arange(len(batch.sweep_tokens) + 1))
    for s, token in enumerate(batch.sweep_tokens):  # one truth file per sweep
        sd = nusc.get("sample_data", token)
        sweep_us[s] = sd["timestamp"]
        sel = order[bounds[s]:bounds[s + 1]]
        if not len(sel):
            continue
        truth = _truth_rows(read_radar_truth(radar_truth_path(dataroot, run.cfg.radar.channel,
                                                              Path(sd["filename"]).name)), proj.pcd_row[sel])
        position[sel], instance[sel] = truth.position_radar_m, truth.instance_token
        truth_v[sel], moving[sel], visible[sel], kind[sel] = (truth.radial_velocity_mps, truth.moving,
                                                              truth.visible, truth.kind)
        refers[sel] = truth.camera_token == batch.camera_tokens[batch.sweep_keyframe[s]]
    camera_us = np.array([k.camera.timestamp_us for k in run.keyframes], dtype=np.int64)
    instance_tokens = tuple(t for k in run.keyframes for t in k.instance_tokens)
    pixels = true_pixels_batch(inputs, position, instance.astype(str), instance_tokens, anno_truth,
                               1e-6 * (camera_us[inputs.keyframe] - sweep_us[inputs.point_sweep]))
    labels = run.radar.labels
    return RadarPoints(
        keyframe=run.radar.keyframe, uv_px=proj.uv_px, depth_m=proj.depth_m, range_m=inputs.range_m,
        kept=run.radar.kept, label_radial_velocity_mps=labels.radial_velocity_mps, label_motion=labels.motion,
        truth_radial_velocity_mps=truth_v, truth_moving=moving, truth_visible=visible, truth_kind=kind,
        truth_refers_to_keyframe=refers, pixels=pixels)


def anno_rows(run: PipelineRun, anno_truth: dict[str, AnnotationMotion],
              ego: list[EgoMotion]) -> tuple[AnnoRows, int]:
    """STAR-Bench-anno labels of the boxes the bench queries (IoU filter, query in image) against truth; also how
    many of those boxes have no devkit box velocity (NaN: no neighbouring annotation)."""
    batch, q = run.batch, run.anno.queries
    finite = np.isfinite(batch.ann_velocity_global_mps).all(axis=1)
    idx = np.flatnonzero(q.selected & finite)
    missing = [batch.ann_tokens[i] for i in idx if batch.ann_tokens[i] not in anno_truth]
    if missing:
        raise StarVLMError(f"annotation_motion.json: no record for sample_annotation '{missing[0]}'")
    truth = [anno_truth[batch.ann_tokens[i]] for i in idx]
    truth_v = np.array([t.velocity_global_mps for t in truth]).reshape(-1, 3)
    kf = batch.ann_keyframe[idx]
    cams = [k.camera for k in run.keyframes]
    v_cam_true = np.array([camera_velocity_global_mps(c.global_from_ego, c.ego_from_camera, e)
                           for c, e in zip(cams, ego)]).reshape(-1, 3)[kf]
    cam_pos = batch.camera_position_global_m[kf]
    query = query_points_global_m(batch.ann_center_global_m[idx], batch.ann_size_wlh_m[idx], run.cfg.anno.query_height_m)
    box_v = batch.ann_velocity_global_mps[idx]
    rows = AnnoRows(
        label_radial_velocity_mps=q.radial_velocity_mps[idx],
        label_box_only_mps=radial_velocity_camera_mps(query, box_v, cam_pos, v_cam_true),
        truth_radial_velocity_mps=anno_radial_velocity_truth_mps(query, truth_v, cam_pos, v_cam_true),
        label_motion=q.motion[idx], truth_moving=np.array([t.moving for t in truth], dtype=bool),
        box_velocity_error_mps=np.linalg.norm(box_v[:, :2] - truth_v[:, :2], axis=1))
    return rows, int((q.selected & ~finite).sum())


def score_filters(run: PipelineRun, inputs: FilterInputs, names: tuple[str, ...]) -> FilterVerdicts:
    """Keep masks of the named filters on the run's points; the configured filter's is the pipeline's own verdict
    (not computed again: its time is the pipeline's, NaN here; tests/audit check it equals the registry's)."""
    kept, seconds = {}, {}
    configured = get_filter(run.cfg.filter.name).name
    for name in names:
        t0 = time.perf_counter()
        kept[name] = run.radar.kept if name == configured else apply_filter(run.cfg.filter, inputs, name)
        seconds[name] = float("nan") if name == configured else time.perf_counter() - t0
    nusc = inputs.lidar_source.nusc if inputs.lidar_source is not None else None
    lidar_keyframes = 0 if nusc is None else sum(LIDAR_CHANNEL in nusc.get("sample", t)["data"]
                                                  for t in run.batch.sample_tokens)
    return FilterVerdicts(kept, seconds, lidar_keyframes)


def collect(dataroot: str | Path, version: str, cfg: BenchConfig,
            filter_names: tuple[str, ...] = tuple(FILTERS), run: PipelineRun | None = None,
            lidar: SharedLidarSource | None = None) -> AuditData:
    """Every keyframe of DATAROOT/VERSION through the pipeline, with its truth and every named filter's verdict.
    run: a PipelineRun of this dataroot and cfg (main job), else one is made; lidar: the SharedLidarSource that
    run's pipeline read through (so the audit's lidar filters reuse its sweeps), else a new one."""
    dataroot = Path(dataroot)
    truth_root(dataroot)
    nusc = open_nuscenes(dataroot, version)
    ego_truth = read_ego_motion(dataroot, version)
    anno_truth = read_annotation_motion(dataroot, version)
    lidar = SharedLidarSource(nusc) if lidar is None else lidar  # what the pipeline read, the audit's filters reuse
    run = run_pipeline(dataroot, version, cfg, nusc=nusc, lidar=lidar) if run is None else run  # main job: its run
    if not len(run):
        reasons = "; ".join(s.reason for s in run.skipped[:3])
        raise StarVLMError(f"{dataroot / version}: no keyframe could be audited ({len(run.skipped)} skipped: "
                           f"{reasons})")
    missing = [t for t in run.batch.camera_tokens if t not in ego_truth]
    if missing:
        raise StarVLMError(f"{dataroot / 'truth' / version / 'ego_motion.json'}: no record for camera "
                           f"sample_data '{missing[0]}'")
    ego = [ego_truth[t] for t in run.batch.camera_tokens]
    inputs = filter_inputs(run, lidar)
    radar = radar_points(run, inputs, nusc, dataroot, anno_truth)
    anno, no_velocity = anno_rows(run, anno_truth, ego)
    verdicts = score_filters(run, inputs, filter_names)
    return AuditData(radar, anno, run.ego_speed_mps, np.array([e.speed_mps for e in ego]), list(run.skipped),
                     no_velocity, verdicts, len(run))
