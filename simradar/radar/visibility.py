"""Radar line of sight: a point is hidden when the ray from the sensor crosses another vehicle's footprint below the
vehicle's roof.

The ray is straight in 3D: where it crosses a blocker's footprint (entry and exit along the BEV segment) its height
is interpolated between the sensor and the point; the point is hidden if the ray inside the footprint meets the
blocker's body, between its ground clearance and its top. So a building facade point 4 m up is seen over a parked
car, a car behind a car is not, and a kerb edge a few cm above the road is seen through the gap under a parked car.
Vehicles are the only blockers (guardrails, posts and signs are too low or thin to shadow a 77 GHz beam here).
A point's own body never blocks it: its points sit on the faces that face the sensor.

A hidden point can still be reached under its blockers, by the road (`underbody_path_loss_db`): the path bounces
off the road in front of the blocker (image method: the straight line from the sensor mirrored below the road to
the point) and, where that line meets a body or its mirror image, is guided through the gap between the road and
the vehicle floor, bouncing between the two every clearance / tan(elevation) metres.
"""
from __future__ import annotations

import numpy as np

from simradar.radar import fast
from simradar.world import Boxes

_END_MARGIN_M = 0.05  # the ray stops this short of the point, so a blocker touching the point does not hide it


def _cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _footprint_crossings(points_global_m: np.ndarray, own_vehicle_index: np.ndarray,
                         sensor_position_global_m: np.ndarray, vehicles: Boxes):
    """The (point, vehicle) pairs whose BEV ray sensor -> point (stopped `_END_MARGIN_M` short) crosses the vehicle's
    footprint, its own vehicle excluded: (P,) point index, (P,) vehicle index, (P,) entry and (P,) exit fractions
    along the ray (in [0, 1]), and (M,) the BEV length in metres of the (shortened) ray."""
    s = np.asarray(sensor_position_global_m, dtype=float)[:2]
    d = np.asarray(points_global_m, dtype=float)[:, :2] - s  # (M, 2) ray
    length = np.linalg.norm(d, axis=1, keepdims=True)
    short = np.maximum(length - _END_MARGIN_M, 0.0)
    d = d * short / np.maximum(length, 1e-9)
    # 1. Candidate pairs: the ray passes within a vehicle's circumscribed circle (a ray that crosses a footprint
    #    edge always does), its own vehicle excluded.
    centre = np.asarray(vehicles.center_global_m, dtype=float)[:, :2] - s  # (V, 2)
    radius2 = 0.25 * (vehicles.size_wlh_m[:, 0] ** 2 + vehicles.size_wlh_m[:, 1] ** 2)  # (V,)
    along = np.clip((d @ centre.T) / np.maximum(np.einsum("md,md->m", d, d), 1e-18)[:, None], 0.0, 1.0)  # (M, V)
    gap2 = (centre[None, :, 0] - along * d[:, None, 0]) ** 2 + (centre[None, :, 1] - along * d[:, None, 1]) ** 2
    near = gap2 <= radius2[None, :] * (1.0 + 1e-9) + 1e-12
    own = np.asarray(own_vehicle_index)
    rows = np.flatnonzero(own >= 0)
    near[rows, own[rows]] = False
    pm, pv = np.nonzero(near)
    # 2. Exact test on those pairs: the segment crosses one of the footprint's four edges.
    corners = vehicles.footprint_global_m[pv]  # (P, 4, 2)
    c = corners - s  # edge starts relative to the sensor
    e = np.roll(corners, -1, axis=1) - corners  # edge vectors
    dd = d[pm, None, :]  # (P, 1, 2)
    denom = _cross2(dd, e)  # (P, 4)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = _cross2(c, e) / denom  # along the ray
        w = _cross2(c, dd) / denom  # along the edge
    crosses = (np.abs(denom) > 1e-12) & (t >= 0) & (t <= 1) & (w >= 0) & (w <= 1)
    any_cross = crosses.any(axis=1)
    t_in = np.where(crosses, t, np.inf).min(axis=1)[any_cross]
    t_out = np.where(crosses, t, -np.inf).max(axis=1)[any_cross]
    return pm[any_cross], pv[any_cross], t_in, t_out, short[:, 0]


def _body_span_m(vehicles: Boxes, pv: np.ndarray, ground_clearance_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(P,) bottom (its ground clearance above the box's bottom) and (P,) roof height of the vehicles `pv`, global z."""
    top = vehicles.center_global_m[pv, 2] + 0.5 * vehicles.size_wlh_m[pv, 2]
    return top - vehicles.size_wlh_m[pv, 2] + ground_clearance_m, top


def _meets_body(z_in_m: np.ndarray, z_out_m: np.ndarray, bottom_m: np.ndarray, top_m: np.ndarray) -> np.ndarray:
    """(P,) bool: a straight path at heights z_in -> z_out across a footprint meets the body [bottom, top]."""
    return (np.minimum(z_in_m, z_out_m) < top_m) & (np.maximum(z_in_m, z_out_m) > bottom_m)


def hidden_by_vehicles(
    points_global_m: np.ndarray,
    own_vehicle_index: np.ndarray,
    sensor_position_global_m: np.ndarray,
    vehicles: Boxes,
    ground_clearance_m: float = 0.0,
    use_numba: bool = True,
) -> np.ndarray:
    """(M,) bool: the ray sensor -> point passes through the body of a vehicle other than its own (its BEV segment
    crosses the footprint, at heights that meet [ground_clearance_m, roof]).

    `own_vehicle_index` (M,) is the point's vehicle index into `vehicles`, or -1 for points not on a vehicle.
    Compiled (`simradar.radar.fast`) when numba is installed and `use_numba`, else in numpy (the reference): the
    same answer.
    """
    m = len(points_global_m)
    hidden = np.zeros(m, dtype=bool)
    if m == 0 or len(vehicles) == 0:
        return hidden
    if use_numba and fast.AVAILABLE:
        return fast.hidden_by_vehicles(points_global_m, own_vehicle_index, sensor_position_global_m, vehicles,
                                       ground_clearance_m, _END_MARGIN_M)
    pm, pv, t_in, t_out, _ = _footprint_crossings(points_global_m, own_vehicle_index, sensor_position_global_m,
                                                  vehicles)
    z_s = float(np.asarray(sensor_position_global_m, dtype=float)[2])
    z_p = np.asarray(points_global_m, dtype=float)[pm, 2]
    bottom, top = _body_span_m(vehicles, pv, ground_clearance_m)
    hidden[pm[_meets_body(z_s + t_in * (z_p - z_s), z_s + t_out * (z_p - z_s), bottom, top)]] = True
    return hidden


def underbody_path_loss_db(
    points_global_m: np.ndarray,
    own_vehicle_index: np.ndarray,
    sensor_position_global_m: np.ndarray,
    vehicles: Boxes,
    ground_clearance_m: float,
    road_reflection: float,
    floor_reflection: float,
) -> np.ndarray:
    """(M,) two-way loss in dB of the path sensor -> road -> (under the blockers) -> point, against free space.

    Flat road at global z = 0, body from its bottom + `ground_clearance_m` to its roof (as `hidden_by_vehicles`).
    The path bounces once off the road before the first blocker (amplitude `road_reflection`); by the image
    method it is the straight line from the mirrored sensor (z -> -z) to the point, at elevation angle e with
    tan e = (z_s + z_p) / R_bev. Across a blocker whose body (or its mirror below the road) that line meets, the
    path is guided between the road and the floor: n = max(1, L tan e / clearance) more bounces over the passage
    length L, alternately road and floor (`floor_reflection`). One way: -20 log10 rho_road - n 10 log10(rho_road
    rho_floor) summed over the blockers; two way: twice that. A blocker with no clearance closes the path (inf).
    """
    m = len(points_global_m)
    if m == 0:
        return np.zeros(0)
    with np.errstate(divide="ignore"):  # a reflection of 0 closes the path: inf
        one_way_db = np.full(m, -20.0 * np.log10(road_reflection))
        bounce_db = -10.0 * np.log10(road_reflection * floor_reflection)
    if len(vehicles) == 0:
        return 2.0 * one_way_db
    pm, pv, t_in, t_out, length_m = _footprint_crossings(points_global_m, own_vehicle_index,
                                                         sensor_position_global_m, vehicles)
    z_s = float(np.asarray(sensor_position_global_m, dtype=float)[2])
    z_p = np.asarray(points_global_m, dtype=float)[pm, 2]
    z_in, z_out = -z_s + t_in * (z_p + z_s), -z_s + t_out * (z_p + z_s)  # the mirrored-sensor line's heights
    bottom, top = _body_span_m(vehicles, pv, ground_clearance_m)
    blocked = _meets_body(z_in, z_out, bottom, top) | _meets_body(-z_in, -z_out, bottom, top)
    tan_elevation = (z_s + z_p) / np.maximum(length_m[pm], 1e-9)
    passage_m = (t_out - t_in) * length_m[pm]
    bounces = (np.maximum(1.0, passage_m * tan_elevation / ground_clearance_m) if ground_clearance_m > 0
               else np.full(len(pm), np.inf))
    guided_db = np.where(blocked, bounces * bounce_db, 0.0)
    np.add.at(one_way_db, pm, guided_db)
    return 2.0 * one_way_db
