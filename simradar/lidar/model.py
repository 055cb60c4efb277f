"""The spinning lidar: one `WorldSnapshot` (at the sweep timestamp) in, one `LidarSweep` (nuScenes points + truth) out.

Steps (global frame unless named):
  1. firings of this revolution (motor speed jitter), their times before the sweep timestamp and their azimuths;
  2. the ego pose at every firing, extrapolated back from the snapshot with its velocity and yaw rate (<= 50 ms);
  3. rays from the sensor at each firing; nearest hit on the ground z = 0, on a box placed at the firing time or
     on the ego's own roof (the lowest beams);
  4. returns: range gate and reflectivity decide detection; Gaussian range noise; intensity from reflectivity;
  5. motion compensation as nuScenes: every point (a no-return as the sensor origin at its firing) expressed in
     the sensor frame at the sweep timestamp. Rows are firing-major, beams (rings) 0..B-1 within a firing.
Steps 3-5 run compiled (simradar.lidar.fast) when numba is installed, else in numpy (`trace_numpy`, the reference
the tests hold the compiled path against); both take the same inputs and random draws.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from simradar.geometry import RigidTransform
from simradar.lidar import beams, raycast, returns
from simradar.lidar.config import LidarConfig
from simradar.world import KIND_EGO, KIND_GROUND, KIND_NO_RETURN, KIND_SCENERY, KIND_VEHICLE, Boxes, WorldSnapshot

EGO_ROOF_ID = "ego/roof"


@dataclass(frozen=True)
class LidarSweep:
    """One revolution: the nuScenes `.pcd.bin` rows and, aligned row by row, the exact truth of every point."""

    timestamp_us: int
    points: np.ndarray  # (N, 5) float32: x, y, z (lidar frame at timestamp_us, m), intensity 0..255, ring index
    range_m: np.ndarray  # (N,) float64 true range from the sensor at its firing to the surface; 0: no return
    kind: np.ndarray  # (N,) uint8 simradar.world KIND_VEHICLE / _SCENERY / _GROUND / _NO_RETURN / _EGO
    body: np.ndarray  # (N,) int64 index into `body_ids`, -1 for ground, no return and the ego
    body_ids: tuple[str, ...]  # ids of snapshot.all_boxes (vehicle instance tokens, 'scenery/...')
    firings: int

    def __len__(self) -> int:
        return len(self.points)


@dataclass(frozen=True)
class SweepBoxes:
    """The boxes a sweep can hit (the world's, then the ego roof) and what each returns."""

    boxes: Boxes
    reflectivity: np.ndarray  # (N,)
    kind: np.ndarray  # (N,) uint8 KIND_VEHICLE / KIND_SCENERY / KIND_EGO
    body: np.ndarray  # (N,) int64 index into snapshot.all_boxes, -1 for the roof


def firing_count(lidar: LidarConfig, rng: np.random.Generator) -> int:
    """Firings in this revolution: the nominal count at a motor speed with relative std `rotation_jitter_rel`."""
    return max(2, int(round(lidar.nominal_firings * (1.0 + lidar.rotation_jitter_rel * rng.standard_normal()))))


def ego_roof(snapshot: WorldSnapshot, lidar: LidarConfig) -> Boxes:
    """The ego's roof as a box in the global frame at the snapshot, moving rigidly with the ego."""
    ego = snapshot.ego
    centre = ego.pose.apply(np.asarray([lidar.ego_roof_center_ego_m], float))
    r = centre[0] - np.asarray(ego.position_global_m, float)
    velocity = np.asarray(ego.velocity_global_mps, float) + ego.yaw_rate_radps * np.array([-r[1], r[0], 0.0])
    return Boxes((EGO_ROOF_ID,), ("ego",), centre, np.asarray([lidar.ego_roof_size_wlh_m], float),
                 np.array([ego.yaw_global_rad]), velocity[None], np.array([ego.yaw_rate_radps]),
                 np.zeros((1, 3), np.uint8), np.zeros(1))


def sweep_boxes(world: Boxes, snapshot: WorldSnapshot, lidar: LidarConfig) -> SweepBoxes:
    """`world` (snapshot.all_boxes) and the ego roof, last."""
    kind = np.where(returns.is_vehicle(world.category), KIND_VEHICLE, KIND_SCENERY)
    return SweepBoxes(
        Boxes.concatenate([world, ego_roof(snapshot, lidar)]),
        np.r_[returns.box_reflectivity(world, lidar), lidar.vehicle_reflectivity],
        np.r_[kind, KIND_EGO].astype(np.uint8),
        np.r_[np.arange(len(world)), -1].astype(np.int64),
    )


@lru_cache(maxsize=16)
def directions_ego(lidar: LidarConfig, firings: int) -> np.ndarray:
    """(F, B, 3) beam directions in the ego frame (read-only, shared by every sweep of F firings)."""
    d = beams.beam_directions(lidar, firings) @ lidar.extrinsic.rotation.T
    d.setflags(write=False)
    return d


@lru_cache(maxsize=16)
def _firing_geometry(lidar: LidarConfig, firings: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """What a revolution of F firings shares with every other one of F firings (read-only): each firing's time
    before the sweep timestamp (s) and heading in the ego frame (rad), the beam elevations (rad) and the angle
    between the spin axis and the ego's z (rad)."""
    ext = lidar.extrinsic
    dt_s = beams.firing_time_before_end_s(lidar, firings)
    az = beams.firing_azimuths_rad(lidar, firings)
    flat = np.stack([np.cos(az), np.sin(az), np.zeros(firings)], axis=-1) @ ext.rotation.T
    heading = np.arctan2(flat[:, 1], flat[:, 0])
    elevation = beams.elevations_rad(lidar)
    for a in (dt_s, heading, elevation):
        a.setflags(write=False)
    return dt_s, heading, elevation, float(np.arccos(np.clip(ext.rotation[2, 2], -1.0, 1.0)))


def sweep_rays(snapshot: WorldSnapshot, lidar: LidarConfig, firings: int) -> raycast.Rays:
    """Steps 1-3: the rays of a revolution ending at `snapshot.timestamp_us`, global frame."""
    ego, ext = snapshot.ego, lidar.extrinsic
    dt_s, heading, elevation, tilt = _firing_geometry(lidar, firings)
    yaw = ego.yaw_global_rad - ego.yaw_rate_radps * dt_s  # (F,)
    position = np.asarray(ego.position_global_m, float) - np.asarray(ego.velocity_global_mps, float) * dt_s[:, None]
    c, s = np.cos(yaw), np.sin(yaw)
    mount = ext.translation_m
    origin = position + np.stack([c * mount[0] - s * mount[1], s * mount[0] + c * mount[1],
                                  np.full(firings, mount[2])], axis=-1)
    return raycast.Rays(origin, directions_ego(lidar, firings), c, s, dt_s, heading + yaw, elevation, tilt)


def trace_numpy(rays: raycast.Rays, sb: SweepBoxes, lidar: LidarConfig, noise: np.ndarray, speckle: np.ndarray,
                to_sensor: RigidTransform) -> tuple[np.ndarray, ...]:
    """Steps 3-5 in numpy: (points (N, 5) float32, true range (N,), kind (N,) uint8, body (N,) int64).

    `noise` (F, B): standard normal draws per ray for the range noise; `speckle` (F, B): uniform draws in [0, 1)
    for the intensity speckle."""
    hits = raycast.nearest(raycast.ground_hits(rays), raycast.box_hits(rays, sb.boxes, lidar.max_range_m))
    on_box = hits.box >= 0
    box = np.maximum(hits.box, 0)
    reflectivity = np.where(on_box, sb.reflectivity[box], lidar.ground_reflectivity)
    seen = returns.detected(hits.range_m, reflectivity, hits.cos_incidence, lidar)
    measured_m = np.where(seen, hits.range_m + lidar.range_noise_m * noise, 0.0)
    intensity = np.where(seen, returns.intensity(reflectivity, hits.cos_incidence, lidar, speckle), 0.0)
    points_global = rays.origin_global_m[:, None, :] + measured_m[..., None] * rays.direction_global
    n = seen.size
    points = np.empty((n, 5), np.float32)
    points[:, :3] = to_sensor.apply(points_global.reshape(-1, 3))
    points[:, 3] = intensity.reshape(-1)
    points[:, 4] = np.tile(np.arange(rays.shape[1], dtype=np.float32), rays.shape[0])
    kind = np.where(~seen, KIND_NO_RETURN, np.where(on_box, sb.kind[box], KIND_GROUND)).astype(np.uint8)
    body = np.where(seen & on_box, sb.body[box], -1)
    return points, np.where(seen, hits.range_m, 0.0).reshape(-1), kind.reshape(-1), body.reshape(-1)


def simulate_sweep(snapshot: WorldSnapshot, lidar: LidarConfig, rng: np.random.Generator,
                   use_numba: bool = True) -> LidarSweep:
    """Simulate the revolution that ends at `snapshot.timestamp_us`; randomness only from `rng`.

    `use_numba=False` forces the numpy reference (the compiled path agrees with it to rounding)."""
    from simradar.lidar import fast

    firings = firing_count(lidar, rng)
    rays = sweep_rays(snapshot, lidar, firings)
    world = snapshot.all_boxes
    sb = sweep_boxes(world, snapshot, lidar)
    noise = rng.standard_normal(rays.shape, dtype=np.float32)  # range noise, in units of range_noise_m
    speckle = rng.random(rays.shape, dtype=np.float32)  # intensity speckle (uniform in dB: 6x cheaper to draw)
    to_sensor = snapshot.ego.pose.compose(lidar.extrinsic).inverse()
    trace = fast.trace if use_numba and fast.AVAILABLE else trace_numpy
    points, range_m, kind, body = trace(rays, sb, lidar, noise, speckle, to_sensor)
    return LidarSweep(int(snapshot.timestamp_us), points, range_m, kind, body, world.ids, firings)
