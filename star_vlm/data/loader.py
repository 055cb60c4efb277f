"""One `KeyframeRecord` per sample, read through the nuScenes devkit's tables exactly as for real nuScenes.

A problem confined to one sample (no CAM_FRONT, truncated pcd, missing image, NaN in a cloud, ...) raises
`SampleError`; the caller counts and reports it. Problems with the whole dataroot raise StarVLMError earlier.
"""
from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from nuscenes.nuscenes import NuScenes
from pyquaternion import Quaternion

from star_vlm.config import BenchConfig
from star_vlm.data.can_bus import can_pose_path, can_velocity_at, load_can_velocity
from star_vlm.data.pcd import read_radar_pcd
from star_vlm.data.records import Annotations, CameraFrame, KeyframeRecord, RadarSweep
from star_vlm.data.tables import get_record, transform_matrix
from star_vlm.errors import StarVLMError
from star_vlm.projection import interpolate_rigid, perturb_extrinsic


class SampleError(StarVLMError):
    """One sample cannot be used; the message names the file or field. The run skips it and counts it.

    `file`: the file at fault (an image, a pcd, a table), also the first word of the message."""

    def __init__(self, message: str, file: str | Path = ""):
        super().__init__(message)
        self.file = str(file)


@dataclass(frozen=True)
class SkippedSample:
    sample_token: str
    reason: str
    file: str = ""  # the file at fault ('' where the reason names a table record instead)

    @staticmethod
    def of(sample_token: str, exc: SampleError) -> "SkippedSample":
        return SkippedSample(sample_token, str(exc), exc.file)

    def as_dict(self) -> dict[str, str]:
        return {"sample_token": self.sample_token, "file": self.file, "reason": self.reason}


def ordered_samples(nusc: NuScenes) -> list[tuple[dict, dict]]:
    """(scene, sample) pairs: scenes by name, samples by timestamp."""
    scenes = {s["token"]: s for s in nusc.scene}
    pairs = [(scenes[s["scene_token"]], s) for s in nusc.sample if s["scene_token"] in scenes]
    return sorted(pairs, key=lambda p: (p[0]["name"], p[1]["timestamp"], p[1]["token"]))


def _pose(nusc: NuScenes, sd: dict) -> np.ndarray:
    pose = get_record(nusc, "ego_pose", sd["ego_pose_token"], f"sample_data {sd['token']}")
    return transform_matrix(pose["translation"], pose["rotation"])


def _calibration(nusc: NuScenes, sd: dict) -> dict:
    return get_record(nusc, "calibrated_sensor", sd["calibrated_sensor_token"], f"sample_data {sd['token']}")


def camera_frame(nusc: NuScenes, token: str) -> CameraFrame:
    sd = get_record(nusc, "sample_data", token, "a camera chain")
    path = Path(nusc.dataroot) / sd["filename"]
    if not path.is_file():
        raise SampleError(f"{path}: camera image not found (sample_data {token})", path)
    cs = _calibration(nusc, sd)
    intrinsic = np.asarray(cs.get("camera_intrinsic") or [], dtype=float)
    if intrinsic.shape != (3, 3) or not np.isfinite(intrinsic).all() or intrinsic[0, 0] <= 0:
        table = Path(nusc.dataroot) / nusc.version / "calibrated_sensor.json"
        raise SampleError(f"{table}: calibrated_sensor {cs['token']}: field 'camera_intrinsic' is not a valid 3x3 "
                          f"matrix", table)
    width, height = int(sd.get("width") or 0), int(sd.get("height") or 0)
    if width <= 0 or height <= 0:
        table = Path(nusc.dataroot) / nusc.version / "sample_data.json"
        raise SampleError(f"{table}: sample_data {token}: fields 'width'/'height' must be positive, got "
                          f"{width}x{height}", table)
    return CameraFrame(token, str(path), int(sd["timestamp"]), width, height, intrinsic,
                       transform_matrix(cs["translation"], cs["rotation"]), _pose(nusc, sd))


def too_few_frames(nusc: NuScenes, camera_token: str, found: int, count: int, stride: int) -> SampleError:
    """The error of a keyframe with only `found` of `count` camera frames (frames.at_scene_start=skip)."""
    table = Path(nusc.dataroot) / nusc.version / "sample_data.json"
    return SampleError(f"{table}: sample_data {camera_token}: only {found} of {count} camera frames before the "
                       f"keyframe at stride {stride} (frames.at_scene_start=skip)", table)


def temporal_tokens(nusc: NuScenes, camera_token: str, count: int, stride: int, at_scene_start: str) -> list[str]:
    """K camera tokens ending at camera_token, oldest first, `stride` prev links apart."""
    tokens = [camera_token]
    current = camera_token
    while len(tokens) < count:
        for _ in range(stride):
            prev = get_record(nusc, "sample_data", current, "a prev link")["prev"]
            if not prev:
                break
            current = prev
        else:
            tokens.append(current)
            continue
        if at_scene_start == "skip":
            raise too_few_frames(nusc, camera_token, len(tokens), count, stride)
        tokens.extend([tokens[-1]] * (count - len(tokens)))
    return tokens[::-1]


def radar_sweeps(nusc: NuScenes, radar_token: str, cfg: BenchConfig) -> tuple[RadarSweep, ...]:
    sweeps = []
    token = radar_token
    while token and len(sweeps) < cfg.radar.sweeps:
        sd = get_record(nusc, "sample_data", token, "a radar chain")
        path = Path(nusc.dataroot) / sd["filename"]
        try:
            points, rows = read_radar_pcd(path, cfg.radar.filter)
        except StarVLMError as exc:
            raise SampleError(str(exc), path) from None
        cs = _calibration(nusc, sd)
        ego_from_radar, global_from_ego = transform_matrix(cs["translation"], cs["rotation"]), _pose(nusc, sd)
        if cfg.perturbation.active:
            ego_from_radar, global_from_ego = _perturbed(nusc, sd, ego_from_radar, global_from_ego, cfg)
        sweeps.append(RadarSweep(token, str(path), int(sd["timestamp"]), points, rows, ego_from_radar,
                                 global_from_ego))
        token = sd["prev"]
    return tuple(sweeps)


def _perturbed(nusc: NuScenes, sd: dict, ego_from_radar: np.ndarray, global_from_ego: np.ndarray,
               cfg: BenchConfig) -> tuple[np.ndarray, np.ndarray]:
    """The radar calibration and ego pose with `cfg.perturbation` applied (see PerturbationSection)."""
    p = cfg.perturbation
    ego_from_radar = perturb_extrinsic(ego_from_radar, np.radians(p.radar_yaw_error_deg), p.radar_translation_error_m)
    if p.radar_time_offset_ms:
        other = sd["next"] if (p.radar_time_offset_ms > 0 and sd["next"]) or not sd["prev"] else sd["prev"]
        if not other:
            raise SampleError(f"sample_data {sd['token']}: no neighbouring radar sweep to interpolate the ego pose "
                              f"for perturbation.radar_time_offset_ms")
        t_other, pose_other = camera_frame_pose(nusc, other)
        t = int(sd["timestamp"])
        global_from_ego = interpolate_rigid(t + 1e3 * p.radar_time_offset_ms, t, global_from_ego, t_other, pose_other)
    return ego_from_radar, global_from_ego


def annotations(nusc: NuScenes, sample: dict, cfg: BenchConfig) -> Annotations:
    rows = []
    for token in sample["anns"]:
        ann = get_record(nusc, "sample_annotation", token, f"sample {sample['token']}")
        if not ann["category_name"].startswith(tuple(cfg.anno.category_prefixes)):
            continue
        attrs = tuple(get_record(nusc, "attribute", a, f"sample_annotation {token}")["name"]
                      for a in ann["attribute_tokens"])
        rows.append((ann, attrs, Quaternion(ann["rotation"]).rotation_matrix, nusc.box_velocity(token)))
    rows.sort(key=lambda r: r[0]["token"])
    m = len(rows)
    return Annotations(
        tokens=tuple(r[0]["token"] for r in rows),
        instance_tokens=tuple(r[0]["instance_token"] for r in rows),
        categories=tuple(r[0]["category_name"] for r in rows),
        attributes=tuple(r[1] for r in rows),
        center_global_m=np.array([r[0]["translation"] for r in rows], dtype=float).reshape(m, 3),
        size_wlh_m=np.array([r[0]["size"] for r in rows], dtype=float).reshape(m, 3),
        rotation_global=np.array([r[2] for r in rows], dtype=float).reshape(m, 3, 3),
        velocity_global_mps=np.array([r[3] for r in rows], dtype=float).reshape(m, 3),
    )


def velocity_pose_pair(nusc: NuScenes, sample: dict, camera_sd: dict) -> tuple[dict, dict] | None:
    """The two sample_data whose ego poses are differenced for the ego velocity, or None if the sample has none.

    The camera's prev and next (centred where both exist); where the camera has neither, or their timestamps do not
    increase, the same rule on another channel of the sample (channels by name): every sample_data carries an ego
    pose, so a camera record without neighbours does not cost the ego label while another channel has them.
    """
    others = sorted((ch, tok) for ch, tok in sample.get("data", {}).items() if tok != camera_sd["token"])
    candidates = [camera_sd] + [get_record(nusc, "sample_data", tok, f"sample {sample['token']}") for _, tok in others]
    for sd in candidates:
        first = get_record(nusc, "sample_data", sd["prev"], "a prev link") if sd["prev"] else sd
        last = get_record(nusc, "sample_data", sd["next"], "a next link") if sd["next"] else sd
        if int(last["timestamp"]) > int(first["timestamp"]):
            return first, last
    return None


def pose_velocities(nusc: NuScenes, sample: dict, camera: CameraFrame) -> tuple[np.ndarray, np.ndarray]:
    """(ego-origin velocity in the ego frame, camera-origin velocity in the global frame) at the camera time, m/s.

    Finite differences of the ego poses of `velocity_pose_pair`; NaN vectors where the sample has no pair (the
    ego question and the anno radial velocities then have no label; motion and radar labels do not need it).
    """
    sd = get_record(nusc, "sample_data", camera.token, "the keyframe")
    pair = velocity_pose_pair(nusc, sample, sd)
    if pair is None:
        return np.full(3, np.nan), np.full(3, np.nan)
    (t_first, first), (t_last, last) = (camera_frame_pose(nusc, p["token"]) for p in pair)
    dt_s = 1e-6 * (t_last - t_first)
    cam_offset = np.append(camera.ego_from_camera[:3, 3], 1.0)
    v_ego_global = (last[:3, 3] - first[:3, 3]) / dt_s
    v_cam_global = ((last @ cam_offset)[:3] - (first @ cam_offset)[:3]) / dt_s
    return camera.global_from_ego[:3, :3].T @ v_ego_global, v_cam_global


def camera_frame_pose(nusc: NuScenes, token: str) -> tuple[int, np.ndarray]:
    sd = get_record(nusc, "sample_data", token, "a camera chain")
    return int(sd["timestamp"]), _pose(nusc, sd)


@lru_cache(maxsize=4)
def _can_stream(path: Path) -> tuple[np.ndarray, np.ndarray]:
    return load_can_velocity(path)


def ego_velocity(nusc: NuScenes, scene_name: str, camera: CameraFrame, from_poses: np.ndarray,
                 source: str) -> tuple[np.ndarray, str]:
    """Ego-frame velocity at the camera time and which source gave it ('can_bus' or 'poses')."""
    if source == "poses":
        return from_poses, "poses"
    path = can_pose_path(nusc.dataroot, scene_name)
    if path.is_file():
        vel = can_velocity_at(*_can_stream(path), camera.timestamp_us)
        if vel is not None:
            return vel, "can_bus"
    if source == "can_bus":
        raise SampleError(f"{path}: no CAN bus pose message near camera time {camera.timestamp_us} (ego.source=can_bus)",
                          path)
    return from_poses, "poses"


def load_keyframe(nusc: NuScenes, scene: dict, sample: dict, cfg: BenchConfig) -> KeyframeRecord:
    """The KeyframeRecord of one sample; SampleError if it cannot be used."""
    for channel in (cfg.projection.camera_channel, cfg.radar.channel):
        if channel not in sample["data"]:
            table = Path(nusc.dataroot) / nusc.version / "sample.json"
            raise SampleError(f"{table}: sample {sample['token']} has no '{channel}' in field 'data'", table)
    cam_token = sample["data"][cfg.projection.camera_channel]
    camera = camera_frame(nusc, cam_token)
    tokens = temporal_tokens(nusc, cam_token, cfg.frames.count, cfg.frames.stride, cfg.frames.at_scene_start)
    frames = tuple(camera if t == cam_token else camera_frame(nusc, t) for t in tokens)
    v_ego_poses, v_cam_global = pose_velocities(nusc, sample, camera)
    v_ego, source = ego_velocity(nusc, scene["name"], camera, v_ego_poses, cfg.ego.source)
    return KeyframeRecord(
        scene_token=scene["token"], scene_name=scene["name"], sample_token=sample["token"],
        timestamp_us=int(sample["timestamp"]), camera=camera, frames=frames,
        sweeps=radar_sweeps(nusc, sample["data"][cfg.radar.channel], cfg),
        annotations=annotations(nusc, sample, cfg), ego_velocity_ego_mps=v_ego, ego_velocity_source=source,
        camera_velocity_global_mps=v_cam_global,
    )


def iter_keyframes(nusc: NuScenes, cfg: BenchConfig) -> Iterator[KeyframeRecord | SkippedSample]:
    """Every sample in order, as a KeyframeRecord or, if it cannot be used, a SkippedSample with the reason."""
    for scene, sample in ordered_samples(nusc):
        try:
            yield load_keyframe(nusc, scene, sample, cfg)
        except SampleError as exc:
            yield SkippedSample.of(sample["token"], exc)
