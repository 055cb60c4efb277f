"""Hand-made scenes for writer tests: an ego driving straight at constant speed behind one car, fake frames and
sweeps in the shapes of simradar.camera.CameraFrame and simradar.radar.RadarSweep."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simradar.config import SimConfig
from simradar.export.pcd import PCD_DTYPE
from simradar.world import KIND_CLUTTER, KIND_SCENERY, KIND_VEHICLE, Boxes, EgoState, RoadGeometry, WorldSnapshot

EGO_SPEED_MPS = 10.0
CAR_SPEED_MPS = 12.0


@dataclass(frozen=True)
class FakeFrame:
    timestamp_us: int
    rgb: np.ndarray
    depth_m: np.ndarray
    instance: np.ndarray


@dataclass(frozen=True)
class FakeSweep:
    fields: np.ndarray
    position_radar_m: np.ndarray
    radial_velocity_mps: np.ndarray
    radial_velocity_comp_mps: np.ndarray
    kind: np.ndarray
    instance_token: np.ndarray
    body_id: np.ndarray
    moving: np.ndarray


def small_config(**export) -> SimConfig:
    return SimConfig.model_validate(
        {"seed": 3, "scenes": 1, "scene_seconds": 1.6,
         "rig": {"camera": {"width_px": 160, "height_px": 90, "fx_px": 126.6, "fy_px": 126.6, "cx_px": 81.6,
                            "cy_px": 49.2}},
         "export": export}
    )


def snapshot(t_us: int, t0_us: int) -> WorldSnapshot:
    t_s = (t_us - t0_us) * 1e-6
    ego = EgoState(t_us, np.array([EGO_SPEED_MPS * t_s, 0.0, 0.0]), 0.0, np.array([EGO_SPEED_MPS, 0.0, 0.0]), 0.0)
    car = Boxes(("car-token",), ("vehicle.car",), np.array([[25.0 + CAR_SPEED_MPS * t_s, 0.0, 0.75]]),
                np.array([[1.8, 4.5, 1.5]]), np.zeros(1), np.array([[CAR_SPEED_MPS, 0.0, 0.0]]), np.zeros(1),
                np.array([[200, 0, 0]], np.uint8), np.array([10.0]))
    parked = Boxes(("parked-token",), ("vehicle.truck",), np.array([[60.0, 6.0, 1.7]]), np.array([[2.5, 10.0, 3.4]]),
                   np.zeros(1), np.zeros((1, 3)), np.zeros(1), np.array([[50, 50, 50]], np.uint8), np.array([20.0]))
    road = RoadGeometry((), ())
    return WorldSnapshot(t_us, ego, Boxes.concatenate([car, parked]), Boxes.empty(), road, frozenset({"parked-token"}))


def frame(config: SimConfig, snap: WorldSnapshot, instance_of) -> FakeFrame:
    cam = config.rig.camera
    depth = np.full((cam.height_px, cam.width_px), 40.0, np.float32)
    instance = np.zeros((cam.height_px, cam.width_px), np.uint16)
    instance[40:50, 70:90] = instance_of(("car-token",))[0]
    rgb = np.full((cam.height_px, cam.width_px, 3), 120, np.uint8)
    return FakeFrame(snap.timestamp_us, rgb, depth, instance)


def sweep(snap: WorldSnapshot, index: int) -> FakeSweep:
    """Three points (car rear face, a post, clutter); every fifth sweep is empty."""
    if index % 5 == 4:
        n = 0
    else:
        n = 3
    fields = np.zeros(n, PCD_DTYPE)
    gap = snap.vehicles.center_global_m[0, 0] - 2.25 - snap.ego.position_global_m[0] - 3.412
    pos = np.array([[gap, 0.0, 0.0], [15.0, -5.0, 0.0], [30.0, 2.0, 0.0]])[:n]
    fields["x"], fields["y"] = pos[:, 0], pos[:, 1]
    fields["ambig_state"] = 3
    kind = np.array([KIND_VEHICLE, KIND_SCENERY, KIND_CLUTTER], np.uint8)[:n]
    return FakeSweep(fields, pos, np.array([2.0, -10.0, 1.0])[:n], np.array([12.0, 0.0, 11.0])[:n], kind,
                     np.array(["car-token", "", ""])[:n], np.array(["car-token", "scenery/post/0001", ""])[:n],
                     np.array([True, False, False])[:n])
