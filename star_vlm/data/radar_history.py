"""Earlier radar sweeps of each keyframe's radar sweep (its devkit `prev` chain) in the global frame: the evidence
the `lidar_surface` filter (star_vlm.filters) uses to confirm that a static-looking radar point is a persistent
surface, not a one-sweep false alarm. Per sweep only the table walk and one pcd read are Python; the transforms are
one vectorised pass. Points are read with the devkit's default state filter, as the pipeline's default.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from nuscenes.nuscenes import NuScenes

from star_vlm.data.batch import KeyframeBatch
from star_vlm.data.pcd import COL, read_radar_pcd
from star_vlm.data.tables import get_record, transform_matrices


@dataclass(frozen=True)
class RadarHistory:
    """Points of up to `sweeps` earlier radar sweeps per keyframe, global frame."""

    xy_global_m: np.ndarray  # (M, 2) global x, y at their own sweep time
    radial_velocity_comp_mps: np.ndarray  # (M,) ego-motion compensated radial velocity, + = receding
    keyframe: np.ndarray  # (M,) int64 keyframe whose radar sweep they precede
    sweep: np.ndarray  # (M,) int64 which earlier sweep (unique over the batch)


def earlier_sweeps(nusc: NuScenes, batch: KeyframeBatch, sweeps: int, radar_filter: str = "default") -> RadarHistory:
    """Up to `sweeps` radar sweeps before each keyframe's own radar sweep that are not sweeps of the batch (fewer at a
    scene start)."""
    own = set(batch.sweep_tokens)
    jobs = []  # (keyframe, sample_data)
    for s in np.flatnonzero(batch.sweep_index == 0):
        sd, found = get_record(nusc, "sample_data", batch.sweep_tokens[s], "a radar sweep of the batch"), 0
        while found < sweeps and sd["prev"]:
            sd = get_record(nusc, "sample_data", sd["prev"], f"sample_data {sd['token']}")
            if sd["token"] not in own:
                jobs.append((int(batch.sweep_keyframe[s]), sd))
                found += 1
    if not jobs:
        return RadarHistory(np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.int64), np.zeros(0, np.int64))
    poses = [get_record(nusc, "ego_pose", sd["ego_pose_token"], f"sample_data {sd['token']}") for _, sd in jobs]
    calibs = [get_record(nusc, "calibrated_sensor", sd["calibrated_sensor_token"], f"sample_data {sd['token']}")
              for _, sd in jobs]
    floats = lambda rows, key, n: np.array([r[key] for r in rows], dtype=float).reshape(-1, n)  # noqa: E731
    global_from_radar = (transform_matrices(floats(poses, "translation", 3), floats(poses, "rotation", 4))
                         @ transform_matrices(floats(calibs, "translation", 3), floats(calibs, "rotation", 4)))
    clouds = [read_radar_pcd(Path(nusc.dataroot) / sd["filename"], radar_filter)[0] for _, sd in jobs]
    counts = [len(c) for c in clouds]
    pts = np.concatenate(clouds)
    m = np.repeat(global_from_radar, counts, axis=0)
    xy = np.einsum("nij,nj->ni", m[:, :2, :3], pts[:, :3]) + m[:, :2, 3]
    r = np.linalg.norm(pts[:, :2], axis=1, keepdims=True)
    unit = np.divide(pts[:, :2], r, out=np.zeros((len(pts), 2)), where=r > 0)
    v_r = np.sum(pts[:, [COL["vx_comp"], COL["vy_comp"]]] * unit, axis=1)
    return RadarHistory(xy, v_r, np.repeat(np.array([b for b, _ in jobs], dtype=np.int64), counts),
                        np.repeat(np.arange(len(jobs)), counts))
