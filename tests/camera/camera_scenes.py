"""Hand-built world snapshots for the camera tests and benchmark (no traffic simulation)."""
from __future__ import annotations

import numpy as np

from simradar.world import Boxes, EgoState, LaneMarking, RoadGeometry, WorldSnapshot

CAR_WLH_M = (1.8, 4.5, 1.5)


def boxes(rows: list[dict]) -> Boxes:
    """Boxes from dicts with keys id, category, center, size, yaw, color (defaults for most); static."""
    if not rows:
        return Boxes.empty()
    n = len(rows)
    get = lambda k, d: np.array([r.get(k, d) for r in rows], dtype=float)  # noqa: E731
    return Boxes(
        tuple(r["id"] for r in rows), tuple(r.get("category", "vehicle.car") for r in rows),
        get("center", (0.0, 0.0, 0.75)), get("size", CAR_WLH_M), get("yaw", 0.0), np.zeros((n, 3)), np.zeros(n),
        np.array([r.get("color", (150, 40, 40)) for r in rows], np.uint8), np.full(n, 10.0),
    )


def ego(yaw_rad: float = 0.0, position_m=(0.0, 0.0, 0.0), timestamp_us: int = 1_000_000) -> EgoState:
    return EgoState(timestamp_us, np.asarray(position_m, float), yaw_rad, np.zeros(3), 0.0)


def empty_road() -> RoadGeometry:
    return RoadGeometry((), ())


def snapshot(vehicles: Boxes | None = None, scenery: Boxes | None = None, road: RoadGeometry | None = None,
             ego_state: EgoState | None = None) -> WorldSnapshot:
    e = ego_state or ego()
    return WorldSnapshot(e.timestamp_us, e, vehicles or Boxes.empty(), scenery or Boxes.empty(), road or empty_road())


def index_of(snap: WorldSnapshot) -> dict[str, int]:
    return {box_id: i + 1 for i, box_id in enumerate(snap.all_boxes.ids)}


def highway(n_vehicles: int = 30, n_guardrail: int = 200, seed: int = 0) -> WorldSnapshot:
    """A straight 3-lane highway along +x (lanes 4 m wide, centred at y = -4, 0, 4), ego at the origin in the
    middle lane, `n_vehicles` cars/vans/trucks/buses ahead and behind, guardrail segments along both edges."""
    rng = np.random.default_rng(seed)
    x0, x1 = -150.0, 1050.0
    lanes = tuple(np.array([[x0, y - 2, 0], [x1, y - 2, 0], [x1, y + 2, 0], [x0, y + 2, 0]]) for y in (-4.0, 0.0, 4.0))
    line = lambda y: np.array([[x, y, 0.0] for x in np.linspace(x0, x1, 25)])  # noqa: E731
    markings = (LaneMarking(line(-6.0), "solid"), LaneMarking(line(-2.0), "dashed"),
                LaneMarking(line(2.0), "dashed"), LaneMarking(line(6.0), "solid"))
    road = RoadGeometry(lanes, markings, (line(-7.0), line(7.0)))
    kinds = [("vehicle.car", (1.8, 4.5, 1.5)), ("vehicle.car", (1.9, 4.8, 1.9)), ("vehicle.truck", (2.5, 12.0, 3.6)),
             ("vehicle.bus.rigid", (2.6, 12.5, 3.3))]
    rows = []
    for i in range(n_vehicles):
        cat, size = kinds[rng.choice(4, p=[0.6, 0.2, 0.12, 0.08])]
        x = rng.uniform(-40, 300) if i else 12.0
        lane = rng.choice([-4.0, 0.0, 4.0]) if i else 0.0
        rows.append(dict(id=f"veh{i:03d}", category=cat, center=(x, lane + rng.normal(0, 0.2), size[2] / 2),
                         size=size, yaw=rng.normal(0, 0.03), color=tuple(int(c) for c in rng.integers(30, 230, 3))))
    seg = 4.0
    rails = []
    for j in range(n_guardrail):
        side = 7.3 if j % 2 else -7.3
        x = -60 + (j // 2) * seg
        rails.append(dict(id=f"scenery/rail{j:04d}", category="static.guardrail", center=(x, side, 0.45),
                          size=(0.25, seg - 0.05, 0.5), color=(165, 168, 170)))
    return snapshot(boxes(rows), boxes(rails), road)
