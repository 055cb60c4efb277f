"""Frozen records of the simulated world at one instant, in the global frame, SI units.

These are what traffic hands to the sensors: the camera and the radar read a `WorldSnapshot` and nothing else.
Static parts of a scene (road, scenery) are shared by reference between snapshots of the same scene.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from simradar.geometry import RigidTransform, box_corners, box_footprint, rotation_z

# Truth `kind` codes of radar detections (truth/RADAR_FRONT/*.npz).
KIND_VEHICLE, KIND_SCENERY, KIND_CLUTTER, KIND_GHOST, KIND_UNDERBODY = 0, 1, 2, 3, 4
# Further `kind` codes of lidar points (truth/LIDAR_TOP/*.npz): vehicle and scenery as above, plus these.
KIND_GROUND, KIND_NO_RETURN, KIND_EGO = 5, 6, 7


@dataclass(frozen=True)
class EgoState:
    """The ego vehicle at `timestamp_us`. The ego frame: x forward, y left, z up, origin rear-axle centre on the ground."""

    timestamp_us: int
    position_global_m: np.ndarray  # (3,) ego-frame origin in the global frame, z = 0
    yaw_global_rad: float
    velocity_global_mps: np.ndarray  # (3,) velocity of the ego-frame origin, global frame
    yaw_rate_radps: float
    acceleration_mps2: float = 0.0  # longitudinal, for reports only

    @property
    def pose(self) -> RigidTransform:
        """ego -> global."""
        return RigidTransform(rotation_z(self.yaw_global_rad), np.asarray(self.position_global_m, dtype=float))

    @property
    def velocity_ego_mps(self) -> np.ndarray:
        """(3,) velocity of the ego-frame origin expressed in the ego frame."""
        return rotation_z(self.yaw_global_rad).T @ np.asarray(self.velocity_global_mps, dtype=float)

    @property
    def speed_mps(self) -> float:
        return float(np.linalg.norm(self.velocity_global_mps))


@dataclass(frozen=True)
class Boxes:
    """N oriented boxes in the global frame (struct of arrays). Vehicles and static scenery share this type.

    `ids` are vehicle instance tokens, or ids starting with 'scenery/' for static scenery.
    `category` is a nuScenes category name for vehicles ('vehicle.car', ...) or 'static.guardrail' /
    'static.post' / 'static.sign' for scenery, in cities also 'static.building' / 'static.barrier' / 'static.pole'.
    """

    ids: tuple[str, ...]
    category: tuple[str, ...]
    center_global_m: np.ndarray  # (N, 3) box centre (z = height / 2 for objects standing on the ground)
    size_wlh_m: np.ndarray  # (N, 3) width, length, height (nuScenes order)
    yaw_global_rad: np.ndarray  # (N,) heading of the length axis
    velocity_global_mps: np.ndarray  # (N, 3) velocity of the box centre
    yaw_rate_radps: np.ndarray  # (N,)
    color_rgb: np.ndarray  # (N, 3) uint8 base paint colour
    rcs_dbsm: np.ndarray  # (N,) radar cross-section of the whole object, dBsm

    def __len__(self) -> int:
        return len(self.ids)

    @property
    def corners_global_m(self) -> np.ndarray:
        """(N, 8, 3) corners; order as `geometry.box_corners`."""
        return box_corners(self.center_global_m, self.size_wlh_m, self.yaw_global_rad)

    @property
    def footprint_global_m(self) -> np.ndarray:
        """(N, 4, 2) ground-plane corners, the x, y of corners_global_m[:, 4:8]; order as `geometry.box_footprint`."""
        return box_footprint(self.center_global_m, self.size_wlh_m, self.yaw_global_rad)

    @property
    def is_vehicle(self) -> np.ndarray:
        return np.array([c.startswith("vehicle.") for c in self.category], dtype=bool)

    @staticmethod
    def empty() -> "Boxes":
        z3 = np.zeros((0, 3))
        return Boxes((), (), z3, z3, np.zeros(0), z3, np.zeros(0), np.zeros((0, 3), np.uint8), np.zeros(0))

    def take(self, index: np.ndarray) -> "Boxes":
        """The subset of boxes at integer or boolean `index`."""
        idx = np.flatnonzero(index) if np.asarray(index).dtype == bool else np.asarray(index, dtype=int)
        return Boxes(
            tuple(self.ids[i] for i in idx),
            tuple(self.category[i] for i in idx),
            self.center_global_m[idx],
            self.size_wlh_m[idx],
            self.yaw_global_rad[idx],
            self.velocity_global_mps[idx],
            self.yaw_rate_radps[idx],
            self.color_rgb[idx],
            self.rcs_dbsm[idx],
        )

    @staticmethod
    def concatenate(parts: "list[Boxes]") -> "Boxes":
        parts = [p for p in parts if len(p)]
        if not parts:
            return Boxes.empty()
        return Boxes(
            sum((p.ids for p in parts), ()),
            sum((p.category for p in parts), ()),
            np.concatenate([p.center_global_m for p in parts]),
            np.concatenate([p.size_wlh_m for p in parts]),
            np.concatenate([p.yaw_global_rad for p in parts]),
            np.concatenate([p.velocity_global_mps for p in parts]),
            np.concatenate([p.yaw_rate_radps for p in parts]),
            np.concatenate([p.color_rgb for p in parts]),
            np.concatenate([p.rcs_dbsm for p in parts]),
        )


@dataclass(frozen=True)
class LaneMarking:
    """A painted line on the ground (z = 0): a polyline sampled along the lane edge."""

    points_global_m: np.ndarray  # (M, 3)
    style: str  # 'solid' | 'dashed'
    width_m: float = 0.15
    dash_length_m: float = 3.0  # painted length of a dash ('dashed' only)
    gap_length_m: float = 9.0  # unpainted length between dashes ('dashed' only)


@dataclass(frozen=True)
class RoadGeometry:
    """The static road of a scene: drivable surface polygons and lane markings, all on z = 0, global frame."""

    surface_polygons_global_m: tuple[np.ndarray, ...]  # each (K, 3), a closed convex or simple polygon
    markings: tuple[LaneMarking, ...]
    guardrail_lines_global_m: tuple[np.ndarray, ...] = ()  # each (M, 3): guardrail polylines (multipath mirrors)
    wall_lines_global_m: tuple[np.ndarray, ...] = ()  # each (M, 3), z = 0: building facade polylines (urban)


@dataclass(frozen=True)
class WorldSnapshot:
    """Everything the sensors see at `timestamp_us`."""

    timestamp_us: int
    ego: EgoState
    vehicles: Boxes  # every vehicle but the ego, moving, stopped or parked
    scenery: Boxes  # static: guardrail segments, posts, signs (velocity 0)
    road: RoadGeometry
    parked_ids: frozenset[str] = field(default_factory=frozenset)  # vehicle ids that are parked (not just stopped)

    @property
    def all_boxes(self) -> Boxes:
        """Vehicles followed by scenery: the solid objects of the scene."""
        return Boxes.concatenate([self.vehicles, self.scenery])
