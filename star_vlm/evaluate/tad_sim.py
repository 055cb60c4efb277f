"""TAD-style ego-motion questions from simulator truth, so that the TADBench scorer runs on sim data.

The subject is the ego vehicle (the camera car). Each keyframe's preceding window (`window_s`, 2 s by default) of the
ego's exact truth is classified into one of the eight TAD phrases by `classify_ego_motion`, with thresholds in
`TADThresholds`; ambiguous windows get no question and are counted by reason. Inputs are read through files only:
speeds from `DIR/truth/<version>/ego_motion.json`, global positions and yaw from the `ego_pose` table, the K
CAM_FRONT frames (oldest first, the last is the keyframe) from the devkit's `sample_data` chain.

Classification of one window (first rule that holds wins; speeds in m/s over all truth samples in the window):
1. Stopped: max speed < stopped_speed_mps.
2. Starting: first speed < stopped_speed_mps and last speed > moving_speed_mps.
3. Stopping: first speed > moving_speed_mps and last speed < stopped_speed_mps.
4. Turn left / right: |net heading change| > turn_heading_deg (sign: counter-clockwise = left).
5. Change lane to the left / right: |final lateral displacement| > lane_change_lateral_m (in the window's initial
   ego frame; +y = left) and |net heading change| < lane_change_max_heading_deg.
6. Straight, constant speed: min speed >= moving_speed_mps, speed range (max - min) < straight_max_speed_change_mps,
   max |heading deviation| < straight_max_heading_deg and max |lateral deviation| < straight_max_lateral_m.
Otherwise the window is skipped with the reason of the first criterion of rule 6 it fails.
"""
from __future__ import annotations

import hashlib
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from star_vlm.errors import StarVLMError
from star_vlm.provenance import provenance
from star_vlm.jsonio import read_json, write_json, write_jsonl
from star_vlm.evaluate.tadbench import MOTION_PHRASES

VQA_QUESTION = ("What best describes the motion of the vehicle in this video segment? Respond with exactly one full "
                "phrase from the following list: " + ", ".join(f"'{p}'" for p in MOTION_PHRASES) + ".")
MCQ_STEM = ("What is the motion of the vehicle in this video segment? Respond with exactly one letter corresponding "
            "to the correct option.")
MCQ_LETTERS = "ABCD"
IMAGE_PLACEHOLDER = "<image>"
CAMERA_CHANNEL = "CAM_FRONT"
# A window needs ego truth within this many seconds of its start (truth comes at >= 12 Hz in a sim export).
WINDOW_COVERAGE_TOLERANCE_S = 0.1


@dataclass(frozen=True)
class TADThresholds:
    """Ego-motion class thresholds (m/s, degrees, metres); see the module docstring for the rules."""

    stopped_speed_mps: float = 0.3
    moving_speed_mps: float = 1.5
    turn_heading_deg: float = 20.0
    lane_change_lateral_m: float = 2.5
    lane_change_max_heading_deg: float = 10.0
    straight_max_speed_change_mps: float = 1.5
    straight_max_heading_deg: float = 5.0
    straight_max_lateral_m: float = 1.0

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not np.isfinite(value) or value <= 0:
                raise StarVLMError(f"TADThresholds: field '{name}' must be a positive number, got {value}")
        if self.stopped_speed_mps >= self.moving_speed_mps:
            raise StarVLMError("TADThresholds: 'stopped_speed_mps' must be below 'moving_speed_mps'")
        if self.straight_max_heading_deg > self.lane_change_max_heading_deg or \
                self.lane_change_max_heading_deg > self.turn_heading_deg:
            raise StarVLMError("TADThresholds: need straight_max_heading_deg <= lane_change_max_heading_deg <= "
                               "turn_heading_deg")
        if self.straight_max_lateral_m >= self.lane_change_lateral_m:
            raise StarVLMError("TADThresholds: 'straight_max_lateral_m' must be below 'lane_change_lateral_m'")


@dataclass(frozen=True)
class EgoTrack:
    """Ego truth samples of one scene, sorted by time: timestamp_us (N,), speed_mps (N,), yaw_global_rad (N,)
    (unwrapped), position_global_m (N, 2) (x east, y north; the ego frame's origin)."""

    timestamp_us: np.ndarray
    speed_mps: np.ndarray
    yaw_global_rad: np.ndarray
    position_global_m: np.ndarray

    def window(self, end_us: int, window_s: float) -> EgoTrack | None:
        """The samples in [end - window_s, end], or None if the track does not reach back to the window start."""
        start_us = end_us - round(window_s * 1e6)
        if self.timestamp_us.size == 0 or self.timestamp_us[0] > start_us + WINDOW_COVERAGE_TOLERANCE_S * 1e6:
            return None
        keep = (self.timestamp_us >= start_us) & (self.timestamp_us <= end_us)
        if keep.sum() < 2:
            return None
        return EgoTrack(self.timestamp_us[keep], self.speed_mps[keep], self.yaw_global_rad[keep],
                        self.position_global_m[keep])


@dataclass(frozen=True)
class MotionVerdict:
    """The window's phrase (None = ambiguous, see `reason`) and the features it was decided on."""

    phrase: str | None
    reason: str  # 'ok' or why no phrase fits: 'slow', 'speed_change', 'heading', 'lateral'
    speed_first_mps: float
    speed_last_mps: float
    heading_change_deg: float  # net, counter-clockwise positive
    lateral_m: float  # final displacement along the initial ego y axis (left positive)


def classify_ego_motion(track: EgoTrack, th: TADThresholds = TADThresholds()) -> MotionVerdict:
    """The TAD phrase of one window of ego truth (rules in the module docstring)."""
    if track.timestamp_us.size < 2:
        raise StarVLMError(f"classify_ego_motion: a window needs >= 2 truth samples, got {track.timestamp_us.size}")
    speed = track.speed_mps
    heading_deg = np.degrees(track.yaw_global_rad - track.yaw_global_rad[0])  # (N,) relative to the window start
    yaw0 = track.yaw_global_rad[0]
    d = track.position_global_m - track.position_global_m[0]  # (N, 2) global frame
    lateral = -np.sin(yaw0) * d[:, 0] + np.cos(yaw0) * d[:, 1]  # (N,) initial ego frame y, left positive
    first, last, dpsi, lat = float(speed[0]), float(speed[-1]), float(heading_deg[-1]), float(lateral[-1])

    def verdict(phrase: str | None, reason: str = "ok") -> MotionVerdict:
        return MotionVerdict(phrase, reason, first, last, dpsi, lat)

    if speed.max() < th.stopped_speed_mps:
        return verdict("Stopped")
    if first < th.stopped_speed_mps and last > th.moving_speed_mps:
        return verdict("Starting")
    if first > th.moving_speed_mps and last < th.stopped_speed_mps:
        return verdict("Stopping")
    if abs(dpsi) > th.turn_heading_deg:
        return verdict("Turn left" if dpsi > 0 else "Turn right")
    if abs(lat) > th.lane_change_lateral_m and abs(dpsi) < th.lane_change_max_heading_deg:
        return verdict("Change lane to the left" if lat > 0 else "Change lane to the right")
    if speed.min() < th.moving_speed_mps:
        return verdict(None, "slow")
    if np.ptp(speed) >= th.straight_max_speed_change_mps:
        return verdict(None, "speed_change")
    if np.abs(heading_deg).max() >= th.straight_max_heading_deg:
        return verdict(None, "heading")
    if np.abs(lateral).max() >= th.straight_max_lateral_m:
        return verdict(None, "lateral")
    return verdict("Straight, constant speed")


def yaw_from_quaternions(wxyz: np.ndarray) -> np.ndarray:
    """(N,) yaw about z (rad, counter-clockwise) of (N, 4) rotation quaternions (w, x, y, z)."""
    w, x, y, z = wxyz.T
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def ego_motion_path(dataroot: str | Path, version: str) -> Path:
    return Path(dataroot) / "truth" / version / "ego_motion.json"


def ego_tracks(nusc, truth_path: Path) -> dict[str, EgoTrack]:
    """One EgoTrack per scene token from every sample_data's ego truth (speed) and ego_pose (position, yaw)."""
    rows = read_json(truth_path, "ego truth file (TAD questions need simulator truth)")
    speed_by_sd: dict[str, float] = {}
    for i, row in enumerate(rows if isinstance(rows, list) else []):
        try:
            speed_by_sd[str(row["sample_data_token"])] = float(row["speed_mps"])
        except (KeyError, TypeError, ValueError):
            raise StarVLMError(f"{truth_path}: record {i} lacks a valid 'sample_data_token' / 'speed_mps'") from None
    if not speed_by_sd:
        raise StarVLMError(f"{truth_path}: expected a non-empty JSON list of ego motion records")
    scene_of_sample = {s["token"]: s["scene_token"] for s in nusc.sample}
    per_scene: dict[str, dict[int, tuple]] = {}
    for sd in nusc.sample_data:
        if sd["token"] not in speed_by_sd:
            raise StarVLMError(f"{truth_path}: no record for sample_data '{sd['token']}' (field 'sample_data_token')")
        pose = nusc.get("ego_pose", sd["ego_pose_token"])
        row = (speed_by_sd[sd["token"]], *pose["rotation"], *pose["translation"][:2])
        per_scene.setdefault(scene_of_sample[sd["sample_token"]], {})[int(pose["timestamp"])] = row
    tracks = {}
    for scene_token, by_time in per_scene.items():
        times = np.array(sorted(by_time), dtype=np.int64)
        data = np.array([by_time[t] for t in times], dtype=float).reshape(-1, 7)  # speed, w, x, y, z, x_m, y_m
        tracks[scene_token] = EgoTrack(times, data[:, 0], np.unwrap(yaw_from_quaternions(data[:, 1:5])), data[:, 5:7])
    return tracks


def frame_tokens(nusc, keyframe_token: str, count: int, window_s: float) -> list[dict]:
    """`count` camera sample_data records spread evenly over the window, oldest first, the last the keyframe.

    Each target time end - window_s * (count - 1 - i) / (count - 1) takes the nearest written frame of the channel's
    prev chain (repeating the oldest frame if the chain starts later).
    """
    chain = [nusc.get("sample_data", keyframe_token)]
    start_us = chain[0]["timestamp"] - window_s * 1e6
    while chain[-1]["prev"] and chain[-1]["timestamp"] > start_us:
        chain.append(nusc.get("sample_data", chain[-1]["prev"]))
    times = np.array([sd["timestamp"] for sd in chain], dtype=float)  # (M,) newest first
    targets = chain[0]["timestamp"] - window_s * 1e6 * np.linspace(1.0, 0.0, count) if count > 1 \
        else np.array([chain[0]["timestamp"]], dtype=float)
    return [chain[int(np.argmin(np.abs(times - t)))] for t in targets]


@dataclass(frozen=True)
class TADSample:
    """One keyframe with a decided phrase; images are absolute paths, oldest first."""

    scene_token: str
    sample_token: str
    camera_token: str
    images: tuple[str, ...]
    frame_timestamps_us: tuple[int, ...]
    verdict: MotionVerdict


def mcq_options(phrase: str, rng: np.random.Generator) -> tuple[tuple[str, ...], str]:
    """(4 option phrases in letter order, the correct letter): the truth plus 3 distractors, shuffled."""
    others = [p for p in MOTION_PHRASES if p != phrase]
    picked = [phrase, *(others[i] for i in rng.choice(len(others), size=len(MCQ_LETTERS) - 1, replace=False))]
    order = rng.permutation(len(picked))
    options = tuple(picked[i] for i in order)
    return options, MCQ_LETTERS[options.index(phrase)]


def sample_rng(seed: int, sample_token: str) -> np.random.Generator:
    """A Generator for one sample, fixed by (seed, token) and independent of the order samples are visited."""
    digest = int.from_bytes(hashlib.sha256(sample_token.encode()).digest()[:8], "little")
    return np.random.default_rng(np.random.SeedSequence([seed, digest]))


def _common(s: TADSample, question: str, answer: str) -> dict[str, Any]:
    v = s.verdict
    return {"question": question, "answer": answer, "scene_token": s.scene_token, "sample_token": s.sample_token,
            "camera_token": s.camera_token, "images": list(s.images),
            "frame_timestamps_us": list(s.frame_timestamps_us), "truth_phrase": v.phrase,
            "messages": [{"role": "user", "content": IMAGE_PLACEHOLDER * len(s.images) + question},
                         {"role": "assistant", "content": answer}],
            "truth_features": {"speed_first_mps": round(v.speed_first_mps, 3),
                               "speed_last_mps": round(v.speed_last_mps, 3),
                               "heading_change_deg": round(v.heading_change_deg, 3),
                               "lateral_m": round(v.lateral_m, 3)}}


def vqa_record(s: TADSample) -> dict[str, Any]:
    return {"id": f"tad-vqa/{s.sample_token}", "options": None, **_common(s, VQA_QUESTION, s.verdict.phrase)}


def mcq_record(s: TADSample, seed: int) -> dict[str, Any]:
    options, letter = mcq_options(s.verdict.phrase, sample_rng(seed, s.sample_token))
    question = MCQ_STEM + " " + " ".join(f"{k}. {o}" for k, o in zip(MCQ_LETTERS, options))
    return {"id": f"tad-mcq/{s.sample_token}", "options": list(options), **_common(s, question, letter)}


@dataclass(frozen=True)
class TADBuild:
    """The generated Exact VQA and MCQ records (JSON-ready dicts, one of each per decided keyframe) and a summary."""

    vqa: tuple[dict, ...]
    mcq: tuple[dict, ...]
    summary: dict = field(default_factory=dict)


def tad_records_from_dataset(dataroot: str | Path, version: str = "v1.0-sim", *, frames: int = 3,
                             window_s: float = 2.0, seed: int = 0,
                             thresholds: TADThresholds = TADThresholds()) -> TADBuild:
    """TAD Exact VQA + MCQ records for every keyframe of DATAROOT whose preceding window has a clear ego phrase."""
    from star_vlm.data.loader import ordered_samples
    from star_vlm.data.tables import open_nuscenes

    if frames < 1 or not np.isfinite(window_s) or window_s <= 0:
        raise StarVLMError(f"tad: need frames >= 1 and window_s > 0 (got frames={frames}, window_s={window_s})")
    nusc = open_nuscenes(dataroot, version)
    tracks = ego_tracks(nusc, ego_motion_path(dataroot, version))
    samples, skipped = [], Counter()
    for scene, sample in ordered_samples(nusc):
        if CAMERA_CHANNEL not in sample["data"]:
            skipped["no_camera"] += 1
            continue
        key = nusc.get("sample_data", sample["data"][CAMERA_CHANNEL])
        window = tracks[scene["token"]].window(int(key["timestamp"]), window_s)
        if window is None:
            skipped["short_history"] += 1
            continue
        verdict = classify_ego_motion(window, thresholds)
        if verdict.phrase is None:
            skipped[verdict.reason] += 1
            continue
        chain = frame_tokens(nusc, key["token"], frames, window_s)
        samples.append(TADSample(scene["token"], sample["token"], key["token"],
                                 tuple(str((Path(dataroot) / sd["filename"]).resolve()) for sd in chain),
                                 tuple(int(sd["timestamp"]) for sd in chain), verdict))
    counts = Counter(s.verdict.phrase for s in samples)
    summary = {**provenance(Path(dataroot).resolve(), version,
                            {"frames": frames, "window_s": window_s, "seed": seed, "thresholds": asdict(thresholds)}),
               "keyframes": len(samples) + sum(skipped.values()), "records_per_file": len(samples),
               "phrase_counts": {p: counts.get(p, 0) for p in MOTION_PHRASES},
               "skipped": sum(skipped.values()), "skipped_by_reason": dict(sorted(skipped.items()))}
    return TADBuild(tuple(vqa_record(s) for s in samples), tuple(mcq_record(s, seed) for s in samples), summary)


def write_tad(build: TADBuild, out: str | Path) -> dict[str, Path]:
    """OUT/tad_vqa.jsonl, OUT/tad_mcq.jsonl, OUT/tad_summary.json (keys sorted); returns the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"vqa": out / "tad_vqa.jsonl", "mcq": out / "tad_mcq.jsonl", "summary": out / "tad_summary.json"}
    for kind in ("vqa", "mcq"):
        rows = getattr(build, kind)
        write_jsonl(paths[kind], rows)
    write_json(paths["summary"], build.summary)
    return paths
