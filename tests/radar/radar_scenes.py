"""Hand-built world snapshots for the radar tests (no traffic simulation)."""
from __future__ import annotations

import numpy as np

from simradar.world import Boxes, EgoState, RoadGeometry, WorldSnapshot

CAR_WLH_M = (1.8, 4.5, 1.5)
TRUCK_WLH_M = (2.5, 12.0, 3.6)


def boxes(rows: list[dict]) -> Boxes:
    """Boxes from dicts with keys id, category, center, size, yaw, velocity, yaw_rate, rcs (defaults for most)."""
    if not rows:
        return Boxes.empty()
    get = lambda k, d: np.array([r.get(k, d) for r in rows], dtype=float)  # noqa: E731
    return Boxes(
        tuple(r["id"] for r in rows), tuple(r.get("category", "vehicle.car") for r in rows),
        get("center", (0.0, 0.0, 0.75)), get("size", CAR_WLH_M), get("yaw", 0.0), get("velocity", (0.0, 0.0, 0.0)),
        get("yaw_rate", 0.0), np.full((len(rows), 3), 128, np.uint8), get("rcs", 10.0),
    )


def ego(speed_mps: float = 0.0, yaw_rate_radps: float = 0.0, yaw_rad: float = 0.0,
        position_m=(0.0, 0.0, 0.0), timestamp_us: int = 1_000_000) -> EgoState:
    v = speed_mps * np.array([np.cos(yaw_rad), np.sin(yaw_rad), 0.0])
    return EgoState(timestamp_us, np.asarray(position_m, float), yaw_rad, v, yaw_rate_radps)


def snapshot(ego_state: EgoState, vehicles: Boxes | None = None, scenery: Boxes | None = None,
             guardrails: tuple[np.ndarray, ...] = (), parked: frozenset[str] = frozenset()) -> WorldSnapshot:
    road = RoadGeometry((), (), guardrails)
    return WorldSnapshot(ego_state.timestamp_us, ego_state, vehicles or Boxes.empty(), scenery or Boxes.empty(),
                         road, parked)


def highway_scene(rng: np.random.Generator, ego_speed_mps: float = 25.0) -> WorldSnapshot:
    """A 3-lane highway along +x like the default traffic: guardrails (4 m segments, 5 dBsm) and posts (every 4 m,
    -2 dBsm) on both edges, signs, ~20 vehicles ahead and behind, two stopped, one parked on the shoulder."""
    lane_y = np.array([0.0, -3.75, -7.5])  # ego in the left lane
    rail_y = (1.875 + 0.75 + 0.8, -7.5 - 1.875 - 3.0 - 0.8)
    x = np.arange(-60.0, 300.0, 4.0)
    scenery, rails = [], []
    for side, y in enumerate(rail_y):
        rails.append(np.array([[-60.0, y, 0.0], [300.0, y, 0.0]]))
        for i, xi in enumerate(x[:-1]):
            scenery.append(dict(id=f"scenery/guardrail/{side}{i:03d}", category="static.guardrail",
                                center=(xi + 2.0, y, 0.6), size=(0.2, 4.0, 0.3), rcs=5.0))
        for i, xi in enumerate(x):
            scenery.append(dict(id=f"scenery/post/{side}{i:03d}", category="static.post",
                                center=(xi, y, 0.375), size=(0.12, 0.12, 0.75), rcs=-2.0))
        for i, xi in enumerate((100.0, 260.0)):
            scenery.append(dict(id=f"scenery/sign/{side}{i}", category="static.sign",
                                center=(xi, y, 2.4), size=(1.6, 0.08, 1.2), rcs=15.0))
    vehicles = []
    n = 20
    xs = np.sort(rng.uniform(-40.0, 220.0, n))
    lanes = rng.integers(0, 3, n)
    for i in range(n):
        if abs(xs[i]) < 8.0 and lanes[i] == 0:
            continue
        truck = rng.random() < 0.2
        size = TRUCK_WLH_M if truck else CAR_WLH_M
        speed = rng.uniform(20.0, 30.0)
        vehicles.append(dict(id=f"veh{i:02d}", category="vehicle.truck" if truck else "vehicle.car",
                             center=(xs[i], lane_y[lanes[i]], size[2] / 2), size=size,
                             velocity=(speed, 0.0, 0.0), rcs=20.0 if truck else 10.0))
    for i, xi in enumerate((60.0, 66.0)):  # two stopped cars in the right lane
        vehicles.append(dict(id=f"stopped{i}", center=(xi, -7.5, 0.75)))
    vehicles.append(dict(id="parked0", center=(40.0, -7.5 - 1.875 - 1.5, 0.75)))
    return snapshot(ego(ego_speed_mps), boxes(vehicles), boxes(scenery), tuple(rails), frozenset({"parked0"}))
