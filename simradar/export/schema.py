"""The 13 nuScenes tables: their fields (the official schema, devkit v1.x) and the rows that do not depend on traffic.

Tokens are 32 hex digits from a hash of their parts (`make_token`), never random: the same run gives the same tokens.
"""
from __future__ import annotations

import hashlib

TABLE_FIELDS: dict[str, tuple[str, ...]] = {
    "attribute": ("token", "name", "description"),
    "calibrated_sensor": ("token", "sensor_token", "translation", "rotation", "camera_intrinsic"),
    "category": ("token", "name", "description"),
    "ego_pose": ("token", "translation", "rotation", "timestamp"),
    "instance": ("token", "category_token", "nbr_annotations", "first_annotation_token", "last_annotation_token"),
    "log": ("token", "logfile", "vehicle", "date_captured", "location"),
    "map": ("token", "log_tokens", "category", "filename"),
    "sample": ("token", "timestamp", "scene_token", "next", "prev"),
    "sample_annotation": (
        "token", "sample_token", "instance_token", "attribute_tokens", "visibility_token", "translation", "size",
        "rotation", "num_lidar_pts", "num_radar_pts", "next", "prev",
    ),
    "sample_data": (
        "token", "sample_token", "ego_pose_token", "calibrated_sensor_token", "filename", "fileformat", "width",
        "height", "timestamp", "is_key_frame", "next", "prev",
    ),
    "scene": ("token", "name", "description", "log_token", "nbr_samples", "first_sample_token", "last_sample_token"),
    "sensor": ("token", "channel", "modality"),
    "visibility": ("token", "level", "description"),
}
TABLE_NAMES = tuple(TABLE_FIELDS)

# nuScenes v1.0 object categories (names as in the dataset; descriptions ours).
CATEGORIES: tuple[tuple[str, str], ...] = (
    ("animal", "An animal."),
    ("human.pedestrian.adult", "An adult pedestrian."),
    ("human.pedestrian.child", "A child pedestrian."),
    ("human.pedestrian.construction_worker", "A pedestrian at work on a construction site."),
    ("human.pedestrian.personal_mobility", "A person on a small personal vehicle (scooter, skateboard)."),
    ("human.pedestrian.police_officer", "A police officer on foot."),
    ("human.pedestrian.stroller", "A stroller."),
    ("human.pedestrian.wheelchair", "A wheelchair."),
    ("movable_object.barrier", "A temporary road barrier."),
    ("movable_object.debris", "Debris on the road."),
    ("movable_object.pushable_pullable", "An object a pedestrian pushes or pulls (trolley, bin)."),
    ("movable_object.trafficcone", "A traffic cone."),
    ("static_object.bicycle_rack", "A rack for bicycles."),
    ("vehicle.bicycle", "A bicycle."),
    ("vehicle.bus.bendy", "An articulated bus."),
    ("vehicle.bus.rigid", "A rigid bus."),
    ("vehicle.car", "A passenger car, van or SUV."),
    ("vehicle.construction", "A construction vehicle."),
    ("vehicle.emergency.ambulance", "An ambulance."),
    ("vehicle.emergency.police", "A police car."),
    ("vehicle.motorcycle", "A motorcycle."),
    ("vehicle.trailer", "A trailer."),
    ("vehicle.truck", "A truck or lorry."),
)
ATTRIBUTES: tuple[tuple[str, str], ...] = (
    ("cycle.with_rider", "A bicycle or motorcycle with a rider."),
    ("cycle.without_rider", "A bicycle or motorcycle without a rider."),
    ("pedestrian.moving", "A pedestrian who moves."),
    ("pedestrian.sitting_lying_down", "A pedestrian who sits or lies down."),
    ("pedestrian.standing", "A pedestrian who stands still."),
    ("vehicle.moving", "A vehicle that moves (box centre faster than the moving threshold)."),
    ("vehicle.parked", "A vehicle parked on the shoulder, with no intention to move."),
    ("vehicle.stopped", "A vehicle standing still in traffic (jam, queue) that will move again."),
)
# nuScenes visibility bins: token, level, description (fraction of the box's projected area visible in the camera).
VISIBILITY: tuple[tuple[str, str, str], ...] = (
    ("1", "v0-40", "visibility of the box is between 0 and 40%"),
    ("2", "v40-60", "visibility of the box is between 40 and 60%"),
    ("3", "v60-80", "visibility of the box is between 60 and 80%"),
    ("4", "v80-100", "visibility of the box is between 80 and 100%"),
)


def make_token(*parts: object) -> str:
    """A 32-hex-digit token from the parts (seed, scene, table, name, ...), stable across runs and machines."""
    return hashlib.sha256("/".join(str(p) for p in parts).encode("utf-8")).hexdigest()[:32]


def category_token(name: str) -> str:
    return make_token("category", name)


def attribute_token(name: str) -> str:
    return make_token("attribute", name)


def visibility_token(fraction_visible: float) -> str:
    """The nuScenes visibility token ('1'..'4') of a visible fraction in [0, 1]."""
    if fraction_visible < 0.4:
        return "1"
    if fraction_visible < 0.6:
        return "2"
    if fraction_visible < 0.8:
        return "3"
    return "4"


def category_rows() -> list[dict]:
    return [{"token": category_token(n), "name": n, "description": d} for n, d in CATEGORIES]


def attribute_rows() -> list[dict]:
    return [{"token": attribute_token(n), "name": n, "description": d} for n, d in ATTRIBUTES]


def visibility_rows() -> list[dict]:
    return [{"token": t, "level": lv, "description": d} for t, lv, d in VISIBILITY]


def check_rows(table: str, rows: list[dict]) -> None:
    """Raise ValueError unless every row of `table` has exactly the schema's fields."""
    wanted = set(TABLE_FIELDS[table])
    for row in rows:
        if set(row) != wanted:
            raise ValueError(f"{table} row {row.get('token')!r}: fields {sorted(row)} != schema {sorted(wanted)}")
