"""Closed-form effects of the pipeline-side calibration perturbations on the tiny simulated dataset."""
from __future__ import annotations

import numpy as np
import pytest

from star_vlm.audit.truth import radar_truth_path, read_annotation_motion, read_ego_motion, read_radar_truth
from star_vlm.config import BenchConfig, PerturbationSection
from star_vlm.data.loader import SkippedSample, iter_keyframes
from star_vlm.data.tables import open_nuscenes
from star_vlm.projection import apply_transform, project_sweep


def _keyframes(root, perturbation: PerturbationSection):
    nusc = open_nuscenes(root, "v1.0-sim")
    cfg = BenchConfig().model_copy(update={"perturbation": perturbation})
    return [k for k in iter_keyframes(nusc, cfg) if not isinstance(k, SkippedSample)]


def test_yaw_error_moves_far_points_by_fx_delta(sim_dataset):
    delta_deg = 1.0
    clean = _keyframes(sim_dataset, PerturbationSection())
    yawed = _keyframes(sim_dataset, PerturbationSection(radar_yaw_error_deg=delta_deg))
    shifts, expected = [], []
    for a, b in zip(clean, yawed):
        uv0, depth0, in0 = project_sweep(a.sweeps[0], a.camera)
        uv1, _, in1 = project_sweep(b.sweeps[0], b.camera)
        rng = np.hypot(a.sweeps[0].points[:, 0], a.sweeps[0].points[:, 1])
        azimuth = np.degrees(np.arctan2(a.sweeps[0].points[:, 1], a.sweeps[0].points[:, 0]))
        far = in0 & in1 & (rng > 50.0) & (np.abs(azimuth) < 5.0)  # near boresight, where the closed form holds
        shifts.append(uv1[far, 0] - uv0[far, 0])
        # a yaw delta about the radar moves a point by r delta sideways, seen at its camera depth
        expected.append(a.camera.intrinsic[0, 0] * np.radians(delta_deg) * rng[far] / depth0[far])
    shift, fx_delta = np.concatenate(shifts), np.concatenate(expected)
    assert len(shift) >= 5
    # A counter-clockwise (leftward) yaw moves points left in the image (u decreases) by ~ fx * delta * r / depth
    # (the camera sits 1.7 m behind the radar, plus the ego's travel between the sweep and the camera frame).
    assert np.all(shift < 0)
    assert np.abs(shift) == pytest.approx(fx_delta, rel=0.05)


def test_time_offset_places_a_car_point_v_rel_dt_from_the_car(sim_dataset):
    dt_s = 0.1
    clean = _keyframes(sim_dataset, PerturbationSection())
    late = _keyframes(sim_dataset, PerturbationSection(radar_time_offset_ms=1e3 * dt_s))
    ego = read_ego_motion(sim_dataset, "v1.0-sim")
    anno = read_annotation_motion(sim_dataset, "v1.0-sim")
    errors, expected = [], []
    for a, b in zip(clean, late):
        sa, sb = a.sweeps[0], b.sweeps[0]
        truth = read_radar_truth(radar_truth_path(sim_dataset, "RADAR_FRONT", sa.path.rsplit("/", 1)[-1]))
        ann = a.annotations
        velocity = {inst: anno[tok].velocity_global_mps for inst, tok in zip(ann.instance_tokens, ann.tokens)}
        on_car = np.array([t in velocity for t in truth.instance_token[sa.pcd_row]])
        if not on_car.any():
            continue
        xyz = sa.points[on_car, :3]
        placed = apply_transform(sb.global_from_ego @ sb.ego_from_radar, xyz)  # where the pipeline puts it
        at_radar_time = apply_transform(sa.global_from_ego @ sa.ego_from_radar, xyz)
        v_car = np.array([velocity[t] for t in truth.instance_token[sa.pcd_row][on_car]])
        # Ego velocity (global) from the truth at the radar sample_data, independent of the ego poses.
        e = ego[sa.token]
        v_ego = sa.global_from_ego[:3, :3] @ e.velocity_ego_mps
        car_at_assumed_time = at_radar_time + v_car * dt_s
        errors.append(placed - car_at_assumed_time)
        expected.append(-(v_car - v_ego) * dt_s)  # -v_rel dt: the point trails the car's relative motion
    err, exp = np.concatenate(errors), np.concatenate(expected)
    assert len(err) >= 5
    assert np.linalg.norm(err[:, :2] - exp[:, :2], axis=1).max() < 0.1 * np.linalg.norm(exp[:, :2], axis=1).max()
