"""Vehicle classes and the highway-env vehicle that drives them.

`SimVehicle` is highway-env's IDM/MOBIL vehicle with three changes: per-instance LENGTH/WIDTH, a jam gap
measured bumper to bumper (so a car stops behind a 16 m truck without overlapping it), and an optional
piecewise-constant speed schedule tracked with bounded acceleration (scripted ego, stop-and-go leaders,
broken-down vehicles). Collisions are switched off so that no impact changes a state in mid-step.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
from highway_env.vehicle.behavior import IDMVehicle

from simradar.traffic.config import VehicleClassConfig

JAM_GAP_M = 2.5  # bumper-to-bumper gap kept at standstill


def instance_token(seed: int, scene_index: int, vehicle_index: int) -> str:
    """32-hex instance token, a pure function of (seed, scene, vehicle index)."""
    return hashlib.sha256(f"simradar/vehicle/{seed}/{scene_index}/{vehicle_index}".encode()).hexdigest()[:32]


@dataclass(frozen=True)
class VehicleSpec:
    """The fixed properties of one vehicle instance."""

    token: str
    category: str  # nuScenes category name
    size_wlh_m: tuple[float, float, float]
    color_rgb: tuple[int, int, int]
    rcs_dbsm: float


def sample_spec(rng: np.random.Generator, classes: dict[str, VehicleClassConfig], token: str) -> VehicleSpec:
    """Draw a class by share, then size, colour and RCS of one instance."""
    names = sorted(classes)
    shares = np.array([classes[n].share for n in names], dtype=float)
    cls = classes[names[int(rng.choice(len(names), p=shares / shares.sum()))]]
    w, l, h = (float(rng.uniform(*getattr(cls, k))) for k in ("width_m", "length_m", "height_m"))
    color = cls.colors_rgb[int(rng.integers(len(cls.colors_rgb)))]
    rcs = float(cls.rcs_dbsm + cls.rcs_spread_db * rng.standard_normal())
    return VehicleSpec(token, cls.category, (w, l, h), tuple(int(c) for c in color), rcs)


@dataclass(frozen=True)
class SpeedSchedule:
    """Piecewise-constant target speed: `speeds_mps[i]` from `times_s[i]` (relative to the scene start) on."""

    times_s: tuple[float, ...]
    speeds_mps: tuple[float, ...]
    accel_mps2: float
    decel_mps2: float
    period_s: float | None = None  # repeat the schedule with this period
    offset_s: float = 0.0  # schedule time at the scene start

    def target(self, t_s: float) -> float:
        t_s = t_s + self.offset_s
        if self.period_s:
            t_s = t_s % self.period_s
        i = int(np.searchsorted(self.times_s, t_s, side="right")) - 1
        return self.speeds_mps[max(i, 0)]

    def acceleration(self, t_s: float, speed_mps: float, tau_s: float = 1.0) -> float:
        """Bounded proportional tracking of the scheduled speed (m/s^2)."""
        return float(np.clip((self.target(t_s) - speed_mps) / tau_s, -self.decel_mps2, self.accel_mps2))


class SimVehicle(IDMVehicle):
    """IDM/MOBIL vehicle with its own size, a bumper-to-bumper jam gap and an optional speed schedule."""

    def __init__(self, road, position, heading: float, speed: float, spec: VehicleSpec, target_speed: float,
                 schedule: SpeedSchedule | None = None, enable_lane_change: bool = True):
        self.WIDTH, self.LENGTH = float(spec.size_wlh_m[0]), float(spec.size_wlh_m[1])
        super().__init__(road, position, heading, speed, target_speed=target_speed,
                         enable_lane_change=enable_lane_change)
        self.spec = spec
        self.schedule = schedule
        self.diagonal = float(np.hypot(self.LENGTH, self.WIDTH))
        self.collidable = False
        self.check_collisions = False

    def desired_gap(self, ego_vehicle, front_vehicle=None, projected: bool = True) -> float:
        """IDM desired centre-to-centre distance: jam gap + half lengths + time gap + approach term."""
        d_star = super().desired_gap(ego_vehicle, front_vehicle, projected)
        return d_star - self.DISTANCE_WANTED + JAM_GAP_M + (ego_vehicle.LENGTH + front_vehicle.LENGTH) / 2

    def govern(self, t_s: float, dt_s: float) -> None:
        """After `act()`: cap the IDM acceleration by the schedule, and never let the speed go below zero."""
        accel = float(self.action["acceleration"])
        if self.schedule is not None:
            accel = min(accel, self.schedule.acceleration(t_s, self.speed))
        accel = max(accel, -self.speed / dt_s)
        steering = float(self.action["steering"]) if self.speed > 0 or accel > 0 else 0.0
        self.action = {"steering": steering, "acceleration": accel}
