"""Fixed-time traffic signals, and a highway-env Road whose vehicles stop at red stop lines.

The urban network is made of unconnected straight lanes only, so `SignalRoad` answers highway-env's hot neighbour
search with numpy over all vehicles at once (the same answer as highway-env's loop for such a network).

On red, a stop line acts for IDM (and MOBIL) as a stationary zero-length obstacle just beyond the painted line: the
`neighbour_vehicles` search returns it as the front vehicle when it is nearer than the real one. The obstacle is
never in `road.vehicles` or `road.objects`, so it is neither sensed nor exported. A vehicle that would need more
than `commit_decel_mps2` to stop when it first meets the red (the dilemma zone) drives on; that choice is kept
until the light turns green again.
"""
from __future__ import annotations

import numpy as np
from highway_env.road.lane import AbstractLane, StraightLane
from highway_env.road.road import LaneIndex, Road
from highway_env.vehicle.objects import Obstacle

from simradar.traffic.config import SignalConfig
from simradar.traffic.urban import StopLine

STOP_BEYOND_LINE_M = 1.5  # obstacle centre beyond the painted line: IDM's jam gap then ends ~1 m before the line


class SignalPlan:
    """Phases of every intersection: main green, all-red, cross green, all-red, starting at per-intersection offsets."""

    def __init__(self, cfg: SignalConfig, offsets_s: np.ndarray):
        self.cfg = cfg
        self.offsets_s = np.asarray(offsets_s, float)

    def is_red(self, intersection: int, group: str, t_s: float) -> bool:
        c = self.cfg
        phase = (t_s + self.offsets_s[intersection]) % c.cycle_s
        if group == "main":
            return phase >= c.main_green_s
        return not (c.main_green_s + c.clearance_s <= phase < c.cycle_s - c.clearance_s)

    def red_for_s(self, intersection: int, group: str, t_s: float) -> float:
        """How long the light of `group` has been red at `t_s` (0 if it is green)."""
        c = self.cfg
        phase = (t_s + self.offsets_s[intersection]) % c.cycle_s
        if not self.is_red(intersection, group, t_s):
            return 0.0
        if group == "main":
            return phase - c.main_green_s
        return phase + c.clearance_s if phase < c.main_green_s + c.clearance_s else phase - (c.cycle_s - c.clearance_s)

    def red_index(self, intersection: int, group: str, t_s: float) -> int:
        """Number of the red period of `group` at `t_s` (one red period never straddles two numbers)."""
        shift = 0.0 if group == "main" else self.cfg.clearance_s  # cross red wraps around the cycle start
        return int(np.floor((t_s + self.offsets_s[intersection] + shift) / self.cfg.cycle_s))


class SignalRoad(Road):
    """A Road whose red stop lines are obstacles for the vehicles that choose (or have chosen) to stop."""

    def __init__(self, network, stop_lines: tuple[StopLine, ...], plan: SignalPlan, **kwargs):
        super().__init__(network, **kwargs)
        self.time_s = 0.0
        self.plan = plan
        self._by_lane: dict[LaneIndex, list[tuple[int, StopLine, Obstacle]]] = {}
        for i, stop in enumerate(stop_lines):
            lane = network.get_lane(stop.lane_index)
            s = stop.s_m + STOP_BEYOND_LINE_M
            obstacle = Obstacle(None, lane.position(s, 0.0), lane.heading_at(s))
            obstacle.LENGTH, obstacle.lane_index, obstacle.lane = 0.0, stop.lane_index, lane
            self._by_lane.setdefault(stop.lane_index, []).append((i, stop, obstacle))
        for entries in self._by_lane.values():
            entries.sort(key=lambda e: e[1].s_m)
        self._choice: dict[tuple[int, int], tuple[int, bool]] = {}  # (vehicle id, stop) -> (red period, stops?)
        self._positions: np.ndarray | None = None  # vehicle positions while `act` runs

    def _stops_for(self, vehicle, stop_index: int, stop: StopLine, gap_m: float) -> bool:
        cycle = self.plan.red_index(stop.intersection, stop.group, self.time_s)
        key = (id(vehicle), stop_index)
        made = self._choice.get(key)
        if made is None or made[0] != cycle:
            speed = max(float(vehicle.speed), 0.0)
            need = speed * speed / (2.0 * gap_m) if gap_m > 0 else np.inf
            made = (cycle, bool(need <= self.plan.cfg.commit_decel_mps2))
            self._choice[key] = made
        return made[1]

    def red_stop_ahead(self, vehicle, lane_index: LaneIndex) -> Obstacle | None:
        """The first red stop line ahead of `vehicle` on `lane_index` that it stops for, as an obstacle."""
        entries = self._by_lane.get(lane_index)
        if not entries:
            return None
        s = self.network.get_lane(lane_index).local_coordinates(vehicle.position)[0]
        front_s = s + vehicle.LENGTH / 2
        for i, stop, obstacle in entries:
            if stop.s_m + STOP_BEYOND_LINE_M <= s:
                continue
            if not self.plan.is_red(stop.intersection, stop.group, self.time_s):
                continue
            if self._stops_for(vehicle, i, stop, stop.s_m - front_s):
                return obstacle
        return None

    def act(self) -> None:
        self._positions = np.array([v.position for v in self.vehicles], float).reshape(-1, 2)
        super().act()
        self._positions = None

    def _neighbours_on(self, vehicle, lane: StraightLane):
        """Front and rear vehicle on an unconnected straight lane (highway-env's search, vectorised)."""
        positions = self._positions
        if positions is None or len(positions) != len(self.vehicles):
            positions = np.array([v.position for v in self.vehicles], float).reshape(-1, 2)
        delta = positions - lane.start
        s_all, r_all = delta @ lane.direction, delta @ lane.direction_lateral
        on = (np.abs(r_all) <= lane.width / 2 + 1) & (s_all >= -AbstractLane.VEHICLE_LENGTH) & \
            (s_all < lane.length + AbstractLane.VEHICLE_LENGTH)
        s = float(np.dot(np.asarray(vehicle.position, float) - lane.start, lane.direction))
        me = [i for i, v in enumerate(self.vehicles) if v is vehicle]
        if me:
            on[me[0]] = False
        ahead, behind = np.flatnonzero(on & (s_all >= s)), np.flatnonzero(on & (s_all < s))
        # highway-env keeps the last of equal candidates: take the last index among ties
        front = self.vehicles[ahead[np.flatnonzero(s_all[ahead] == s_all[ahead].min())[-1]]] if len(ahead) else None
        rear = self.vehicles[behind[np.flatnonzero(s_all[behind] == s_all[behind].max())[-1]]] if len(behind) else None
        return front, rear

    def neighbour_vehicles(self, vehicle, lane_index: LaneIndex = None):
        lane_index = lane_index or vehicle.lane_index
        if not lane_index:
            return None, None
        front, rear = self._neighbours_on(vehicle, self.network.get_lane(lane_index))
        stop = self.red_stop_ahead(vehicle, lane_index)
        if stop is None:
            return front, rear
        if front is None:
            return stop, rear
        lane = self.network.get_lane(lane_index)
        s_front = lane.local_coordinates(front.position)[0]
        s_stop = lane.local_coordinates(stop.position)[0]
        return (stop if s_stop < s_front else front), rear

    def forget(self, vehicle) -> None:
        """Drop the stop choices of a vehicle that leaves the road."""
        for key in [k for k in self._choice if k[0] == id(vehicle)]:
            del self._choice[key]
