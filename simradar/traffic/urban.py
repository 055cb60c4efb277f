"""A straight city street with signalised cross streets: its highway-env lanes, stop lines and painted road.

highway-env frame (x forward along the main street, y to the right). Forward lanes (the ego's direction, +x) lie
at y > 0, right of the centre line y = 0; opposing lanes (-x) at y < 0; so traffic keeps right. Each lane is one
`StraightLane` over the whole street (nodes 'w0' -> 'e0' forward, 'e1' -> 'w1' opposing; cross street k: 'c{k}s'
-> 'c{k}n' northbound in the global frame, 'c{k}n2' -> 'c{k}s2' southbound), so no lane connects to another and the
lane count stays small (highway-env looks every vehicle's lane up among all lanes at every step). Stop lines are
positions along these lanes, not lane ends. Beyond each carriageway edge lies a parking strip (asphalt) and then
the sidewalk up to the building fronts.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from highway_env.road.lane import LineType, StraightLane
from highway_env.road.road import LaneIndex, RoadNetwork

from simradar.traffic.config import TrafficConfig
from simradar.traffic.straight import StraightNetwork
from simradar.world import LaneMarking, RoadGeometry

N, S, C = LineType.NONE, LineType.STRIPED, LineType.CONTINUOUS
STREET_BEHIND_M = 300.0  # main street start behind the ego start (x = 0)
STREET_BEYOND_M = 650.0  # ... and its end beyond the farthest reachable ego position
NO_PARKING_M = 5.0  # kerb kept free beyond each stop line (and beyond the crosswalk on the far side)
POLYGON_STEP_M = 20.0  # vertex spacing along long asphalt edges
STOP_LINE_WIDTH_M, CROSSWALK_STRIPE_M, CENTRE_LINE_GAP_M = 0.4, 0.5, 0.3


@dataclass(frozen=True)
class StopLine:
    """Where vehicles on `lane_index` stop on red: the painted line at `s_m` along the lane."""

    lane_index: LaneIndex
    s_m: float
    intersection: int
    group: str  # 'main' (main street approaches) or 'cross'


@dataclass(frozen=True)
class Street:
    """Cross-section and intersections of the main street (highway-env frame, metres)."""

    x_start_m: float
    x_end_m: float
    intersections_x_m: tuple[float, ...]
    lane_width_m: float
    forward_lanes: int
    opposing_lanes: int
    parking_width_m: float
    sidewalk_width_m: float
    cross_half_width_m: float  # half the cross street's carriageway (one lane each way)
    cross_length_m: float  # each side of the centre line
    crosswalk_width_m: float
    stop_setback_m: float

    @property
    def right_edge_y_m(self) -> float:
        """Carriageway edge right of the forward lanes (the ego's kerb side is beyond the parking strip)."""
        return self.forward_lanes * self.lane_width_m

    @property
    def left_edge_y_m(self) -> float:
        return -self.opposing_lanes * self.lane_width_m

    def kerb_y_m(self, side: int) -> float:
        """Kerb line (outer edge of the parking strip) on side +1 (right, y > 0) or -1 (left)."""
        return self.right_edge_y_m + self.parking_width_m if side > 0 else self.left_edge_y_m - self.parking_width_m

    @property
    def stop_offset_m(self) -> float:
        """Distance from an intersection centre to the main street's stop lines."""
        return self.cross_half_width_m + self.crosswalk_width_m + self.stop_setback_m

    def free_kerb(self, x_lo_m: float, x_hi_m: float) -> list[tuple[float, float]]:
        """Kerb stretches (x ranges) inside [x_lo, x_hi] clear of every intersection and its no-parking zone."""
        reserved = self.stop_offset_m + NO_PARKING_M
        stretches, x = [], x_lo_m
        for xc in self.intersections_x_m:
            if xc - reserved > x:
                stretches.append((x, min(xc - reserved, x_hi_m)))
            x = max(x, xc + reserved)
        if x < x_hi_m:
            stretches.append((x, x_hi_m))
        return [(a, b) for a, b in stretches if b - a > 1.0]


def build_street(cfg: TrafficConfig, reach_m: float) -> tuple[RoadNetwork, Street, tuple[StopLine, ...]]:
    """The network of the urban scenario for an ego that drives at most `reach_m` from x = 0."""
    u, w, n_f, n_o, v = cfg.urban, cfg.lane_width_m, cfg.lanes_count, cfg.urban.opposing_lanes_count, \
        cfg.speed_limit_mps
    x0, x1 = -STREET_BEHIND_M, reach_m + STREET_BEYOND_M
    ks = np.arange(np.ceil((x0 + u.block_length_m / 2 - u.first_intersection_ahead_m) / u.block_length_m),
                   np.floor((x1 - u.block_length_m / 2 - u.first_intersection_ahead_m) / u.block_length_m) + 1)
    street = Street(x0, x1, tuple(float(u.first_intersection_ahead_m + k * u.block_length_m) for k in ks), w, n_f,
                    n_o, u.parking_width_m, u.scenery.sidewalk_width_m, u.cross_lane_width_m,
                    u.cross_street_length_m, u.crosswalk_width_m, u.signals.stop_line_setback_m)
    net, stops = StraightNetwork(), []
    for i in range(n_f):
        y = (i + 0.5) * w
        net.add_lane("w0", "e0", StraightLane([x0, y], [x1, y], width=w, line_types=(C if i == 0 else S, N),
                                              speed_limit=v))
    for j in range(n_o):
        y = -(j + 0.5) * w
        net.add_lane("e1", "w1", StraightLane([x1, y], [x0, y], width=w, line_types=(C if j == 0 else S, N),
                                              speed_limit=v))
    half, length = street.cross_half_width_m, street.cross_length_m
    y_right_stop = street.kerb_y_m(+1) + u.crosswalk_width_m + u.signals.stop_line_setback_m
    y_left_stop = street.kerb_y_m(-1) - u.crosswalk_width_m - u.signals.stop_line_setback_m
    for k, xc in enumerate(street.intersections_x_m):
        for i in range(n_f):
            stops.append(StopLine(("w0", "e0", i), xc - street.stop_offset_m - x0, k, "main"))
        for j in range(n_o):
            stops.append(StopLine(("e1", "w1", j), x1 - (xc + street.stop_offset_m), k, "main"))
        north, south = (f"c{k}s", f"c{k}n", 0), (f"c{k}n2", f"c{k}s2", 0)
        net.add_lane(*north[:2], StraightLane([xc + half / 2, length], [xc + half / 2, -length], width=half,
                                              line_types=(C, N), speed_limit=v))
        net.add_lane(*south[:2], StraightLane([xc - half / 2, -length], [xc - half / 2, length], width=half,
                                              line_types=(C, N), speed_limit=v))
        stops.append(StopLine(north, length - y_right_stop, k, "cross"))
        stops.append(StopLine(south, length + y_left_stop, k, "cross"))
    return net, street, tuple(stops)


def _lift(points_hw: np.ndarray) -> np.ndarray:
    """(M, 2) highway-env points -> (M, 3) global points on the ground."""
    points_hw = np.asarray(points_hw, float).reshape(-1, 2)
    return np.column_stack([points_hw[:, 0], -points_hw[:, 1], np.zeros(len(points_hw))])


def _rectangle(x_a: float, x_b: float, y_a: float, y_b: float) -> np.ndarray:
    """A rectangle with vertices every POLYGON_STEP_M along its edges (global frame)."""
    xs = np.linspace(x_a, x_b, max(int(np.ceil((x_b - x_a) / POLYGON_STEP_M)), 1) + 1)
    ys = np.linspace(y_a, y_b, max(int(np.ceil((y_b - y_a) / POLYGON_STEP_M)), 1) + 1)
    ring = np.concatenate([np.column_stack([xs, np.full(len(xs), y_a)]),
                           np.column_stack([np.full(len(ys), x_b), ys])[1:],
                           np.column_stack([xs[::-1], np.full(len(xs), y_b)])[1:],
                           np.column_stack([np.full(len(ys), x_a), ys[::-1]])[1:-1]])
    return _lift(ring)


def _line(x_a: float, x_b: float, y: float) -> np.ndarray:
    return _lift([[x_a, y], [x_b, y]])


def street_road(street: Street, x_lo_m: float, x_hi_m: float) -> RoadGeometry:
    """Asphalt and paint of the street inside [x_lo, x_hi]: carriageway and parking strips, cross streets, lane
    lines per block (dashed between same-direction lanes, a double solid centre line, solid edge lines), stop lines
    and zebra crosswalks."""
    y_lo, y_hi = street.kerb_y_m(-1), street.kerb_y_m(+1)
    polygons = [_rectangle(x_lo_m, x_hi_m, y_lo, y_hi)]
    markings: list[LaneMarking] = []
    w, half, cw = street.lane_width_m, street.cross_half_width_m, street.crosswalk_width_m
    inside = [xc for xc in street.intersections_x_m if x_lo_m - street.cross_half_width_m < xc < x_hi_m + half]
    blocks, x = [], x_lo_m
    for xc in inside:
        blocks.append((x, xc - half - cw))
        x = xc + half + cw
    blocks.append((x, x_hi_m))
    for a, b in blocks:
        if b - a < 1.0:
            continue
        for y in [i * w for i in range(1, street.forward_lanes)] + [-j * w for j in range(1, street.opposing_lanes)]:
            markings.append(LaneMarking(_line(a, b, y), "dashed"))
        for y in (street.right_edge_y_m, street.left_edge_y_m) if street.opposing_lanes else (street.right_edge_y_m,):
            markings.append(LaneMarking(_line(a, b, y), "solid"))
        if street.opposing_lanes:
            for dy in (-CENTRE_LINE_GAP_M / 2, CENTRE_LINE_GAP_M / 2):
                markings.append(LaneMarking(_line(a, b, dy), "solid"))
        else:
            markings.append(LaneMarking(_line(a, b, 0.0), "solid"))
    stripe = dict(style="dashed", width_m=cw, dash_length_m=CROSSWALK_STRIPE_M, gap_length_m=CROSSWALK_STRIPE_M)
    for xc in inside:
        polygons += [_rectangle(xc - half, xc + half, -street.cross_length_m, y_lo),
                     _rectangle(xc - half, xc + half, y_hi, street.cross_length_m)]
        for sign in (-1.0, 1.0):  # zebras across the main street, each side of the intersection
            x_mid = xc + sign * (half + cw / 2)
            markings.append(LaneMarking(_lift([[x_mid, y_lo], [x_mid, y_hi]]), **stripe))
        for y_a, y_b in ((y_hi, y_hi + cw), (y_lo - cw, y_lo)):  # zebras across the cross street
            y_mid = (y_a + y_b) / 2
            markings.append(LaneMarking(_lift([[xc - half, y_mid], [xc + half, y_mid]]), **stripe))
        x_f, x_o = xc - street.stop_offset_m, xc + street.stop_offset_m
        markings.append(LaneMarking(_lift([[x_f, 0.0], [x_f, street.right_edge_y_m]]), "solid", STOP_LINE_WIDTH_M))
        if street.opposing_lanes:
            markings.append(LaneMarking(_lift([[x_o, street.left_edge_y_m], [x_o, 0.0]]), "solid", STOP_LINE_WIDTH_M))
        for y_a, y_b in ((y_hi, street.cross_length_m), (-street.cross_length_m, y_lo)):
            markings.append(LaneMarking(_lift([[xc, y_a], [xc, y_b]]), "dashed"))
    return RoadGeometry(tuple(polygons), tuple(markings))
