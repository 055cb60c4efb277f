"""Road networks of the scenarios, built from highway-env lanes (highway-env frame: x forward, y to the right).

Line types carry a meaning here: `CONTINUOUS_LINE` marks an outer road edge that has a shoulder and a guardrail,
`CONTINUOUS` a solid line without one, `STRIPED` a dashed line.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from highway_env.road.lane import CircularLane, LineType, SineLane, StraightLane
from highway_env.road.road import LaneIndex, RoadNetwork

from simradar.traffic.config import TrafficConfig
from simradar.traffic.urban import StopLine, Street, build_street

N, S, C, EDGE = LineType.NONE, LineType.STRIPED, LineType.CONTINUOUS, LineType.CONTINUOUS_LINE
ROAD_START_X_M, ROAD_END_X_M = -400.0, 30000.0  # straight roads, highway-env x; the ego starts at x = 0


@dataclass(frozen=True)
class Layout:
    """A road network, the ego's path through it, and where traffic may be spawned."""

    network: RoadNetwork
    ego_path: tuple[tuple[LaneIndex, ...], ...]  # per lane across the road: the chain of segments along the ego path
    ego_start_s_m: float  # longitudinal start of the ego along its chain
    spawn_chains: tuple[tuple[LaneIndex, ...], ...]  # chains traffic is spread over (incl. the ego path lanes)
    destinations: tuple[str, ...] = ()  # route end nodes (empty: follow the road)
    ego_destination: str | None = None
    corridor: bool = True  # True: scenery clipped to an x range along the road; False: the whole (small) network
    # Urban only: spawn chains beyond the ego path run along it (opposing lanes) and are filled around the ego;
    # cross-street chains get their own vehicles; the street, and its stop lines.
    spawn_along: bool = False
    cross_chains: tuple[tuple[LaneIndex, ...], ...] = ()
    street: Street | None = None
    stop_lines: tuple[StopLine, ...] = ()


def chain_lane_at(network: RoadNetwork, chain: tuple[LaneIndex, ...], s_m: float) -> tuple[LaneIndex, float]:
    """The segment of `chain` containing the chain distance `s_m`, and the longitudinal inside it."""
    for index in chain:
        length = network.get_lane(index).length
        if s_m < length or index == chain[-1]:
            return index, s_m
        s_m -= length
    raise ValueError("empty chain")


def _highway(cfg: TrafficConfig) -> Layout:
    net, w, n = RoadNetwork(), cfg.lane_width_m, cfg.lanes_count
    for i in range(n):
        lines = (EDGE if i == 0 else S, EDGE if i == n - 1 else N)
        net.add_lane("a", "b", StraightLane([ROAD_START_X_M, i * w], [ROAD_END_X_M, i * w], width=w,
                                            line_types=lines, speed_limit=cfg.speed_limit_mps))
    path = tuple((("a", "b", i),) for i in range(n))
    return Layout(net, path, -ROAD_START_X_M, path)


def _merge(cfg: TrafficConfig) -> Layout:
    """Main road with an on-ramp from the right: ramp, converging sine, parallel merge lane, then the main road."""
    net, w, n, v = RoadNetwork(), cfg.lane_width_m, cfg.lanes_count, cfg.speed_limit_mps
    x_b, x_c, x_d = 200.0, 280.0, 380.0  # sine starts, merge lane starts, merge lane ends
    right = {("a", "b"): EDGE, ("b", "c"): C, ("c", "d"): S, ("d", "e"): EDGE}
    xs = {"a": ROAD_START_X_M, "b": x_b, "c": x_c, "d": x_d, "e": ROAD_END_X_M}
    for (f, t), right_type in right.items():
        for i in range(n):
            lines = (EDGE if i == 0 else S, right_type if i == n - 1 else N)
            net.add_lane(f, t, StraightLane([xs[f], i * w], [xs[t], i * w], width=w, line_types=lines, speed_limit=v))
    y_merge, amplitude = n * w, 3.25
    y_ramp = y_merge + 2 * amplitude
    ramp = StraightLane([-150.0, y_ramp], [x_b, y_ramp], width=w, line_types=(C, EDGE), forbidden=True,
                        speed_limit=v)
    net.add_lane("j", "b", ramp)
    net.add_lane("b", "c", SineLane([x_b, y_ramp - amplitude], [x_c, y_ramp - amplitude], amplitude,
                                    np.pi / (x_c - x_b), np.pi / 2, width=w, line_types=(C, EDGE), forbidden=True,
                                    speed_limit=v))
    net.add_lane("c", "d", StraightLane([x_c, y_merge], [x_d, y_merge], width=w, line_types=(N, EDGE), speed_limit=v))
    path = tuple(tuple((a, b, i) for a, b in right) for i in range(n))
    ramp_chain = (("j", "b", 0), ("b", "c", n), ("c", "d", n))
    return Layout(net, path, -ROAD_START_X_M, path + (ramp_chain,))


def _rotate(points: list[float], angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    x, y = points
    return np.array([c * x - s * y, s * x + c * y])


def _roundabout(cfg: TrafficConfig) -> Layout:
    """Two-lane roundabout (radius 20 m) with four single-lane arms; the ego enters from the south arm."""
    net, v = RoadNetwork(), cfg.speed_limit_mps
    radius, alpha, access, dev, amp = 20.0, np.radians(24.0), 220.0, 85.0, 5.0
    arms = ("s", "e", "n", "w")  # arm k is the south arm rotated by -k * 90 deg (highway-env frame)
    radii = (radius, radius + 4.0)
    ring_lines = ((C, S), (N, C))
    for k, arm in enumerate(arms):
        nxt = arms[(k + 1) % 4]
        phi, phi_next = np.pi / 2 - k * np.pi / 2, np.pi / 2 - (k + 1) * np.pi / 2
        for lane in range(2):
            net.add_lane(arm + "e", nxt + "x", CircularLane([0, 0], radii[lane], phi - alpha, phi_next + alpha,
                                                            clockwise=False, line_types=ring_lines[lane],
                                                            speed_limit=v))
            net.add_lane(nxt + "x", nxt + "e", CircularLane([0, 0], radii[lane], phi_next + alpha, phi_next - alpha,
                                                            clockwise=False, line_types=ring_lines[lane],
                                                            speed_limit=v))
        rot = -k * np.pi / 2
        pulsation, d_st = 2 * np.pi / dev, 0.2 * dev
        d_en = dev - d_st
        net.add_lane(arm + "er", arm + "es", StraightLane(_rotate([2, access], rot), _rotate([2, dev / 2], rot),
                                                          line_types=(S, EDGE), speed_limit=v))
        net.add_lane(arm + "es", arm + "e", SineLane(_rotate([2 + amp, dev / 2], rot),
                                                     _rotate([2 + amp, dev / 2 - d_st], rot), amp, pulsation,
                                                     -np.pi / 2, line_types=(C, C), speed_limit=v))
        net.add_lane(arm + "x", arm + "xs", SineLane(_rotate([-2 - amp, -dev / 2 + d_en], rot),
                                                     _rotate([-2 - amp, dev / 2], rot), amp, pulsation,
                                                     -np.pi / 2 + pulsation * d_en, line_types=(C, C), speed_limit=v))
        net.add_lane(arm + "xs", arm + "xr", StraightLane(_rotate([-2, dev / 2], rot), _rotate([-2, access], rot),
                                                          line_types=(N, EDGE), speed_limit=v))
    ego_path = ((("ser", "ses", 0),),)
    spawn = ego_path + tuple(((a + "er", a + "es", 0),) for a in arms[1:]) + tuple(
        ((a + "e", arms[(k + 1) % 4] + "x", lane),) for k, a in enumerate(arms) for lane in range(2))
    return Layout(net, ego_path, 40.0, spawn, destinations=tuple(a + "xr" for a in arms), ego_destination="nxr",
                  corridor=False)


def _urban(cfg: TrafficConfig, reach_m: float) -> Layout:
    """A straight two-way (or one-way) city street with signalised cross streets (see urban.py)."""
    net, street, stops = build_street(cfg, reach_m)
    path = tuple((("w0", "e0", i),) for i in range(cfg.lanes_count))
    opposing = tuple((("e1", "w1", j),) for j in range(cfg.urban.opposing_lanes_count))
    cross = tuple(((f"c{k}s", f"c{k}n", 0),) for k in range(len(street.intersections_x_m))) + tuple(
        ((f"c{k}n2", f"c{k}s2", 0),) for k in range(len(street.intersections_x_m)))
    return Layout(net, path, -street.x_start_m, path + opposing, spawn_along=True, cross_chains=cross, street=street,
                  stop_lines=stops)


BUILDERS = {"highway": _highway, "merge": _merge, "roundabout": _roundabout}


def build_layout(cfg: TrafficConfig, reach_m: float = 0.0) -> Layout:
    """The road network of `cfg.scenario`; `reach_m`: how far the ego can drive (sizes the urban street)."""
    if cfg.scenario == "urban":
        return _urban(cfg, reach_m)
    return BUILDERS[cfg.scenario](cfg)
