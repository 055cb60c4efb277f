"""A highway-env Road whose neighbour search reads each lane's vehicles once per decision step.

IDM and MOBIL ask `Road.neighbour_vehicles(vehicle, lane_index)` about 35 times per step on a 30-vehicle highway,
and each call projects every vehicle onto the lane and its connected segments (`local_coordinates`, `on_lane`):
the traffic's largest cost. No position changes while `Road.act()` decides the actions, so `NeighbourRoad.act()`
projects the vehicles onto a lane the first time that lane is asked about and answers every later question about
it from that table: the same projections, the same comparisons in the same order, the same answer as highway-env's
loop (tests/traffic/test_neighbours.py checks them against each other). Outside `act()` the search is highway-env's.
"""
from __future__ import annotations

from highway_env.road.road import LaneIndex, Road
from highway_env.vehicle.objects import Landmark


class NeighbourRoad(Road):
    """`Road` with neighbour tables per lane, valid during `act()`."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._tables: dict[LaneIndex, list] | None = None

    def act(self) -> None:
        self._tables = {}
        try:
            super().act()
        finally:
            self._tables = None

    def _lanes_offsets(self, lane_index: LaneIndex) -> list:
        """The lane and, with connected lanes, its next and previous segments with their longitudinal offsets
        (highway-env's order)."""
        lane = self.network.get_lane(lane_index)
        lanes_offsets = [(lane, 0)]
        if self.neighbour_vehicles_connected_lanes:
            _from, _to, _id = lane_index
            for next_lanes in self.network.graph.get(_to, {}).values():
                if _id < len(next_lanes):
                    lanes_offsets.append((next_lanes[_id], lane.length))
                elif next_lanes:
                    lanes_offsets.append((next_lanes[0], lane.length))
            for to_dict in self.network.graph.values():
                if _from in to_dict:
                    prev_lanes = to_dict[_from]
                    if _id < len(prev_lanes):
                        prev_lane = prev_lanes[_id]
                    elif prev_lanes:
                        prev_lane = prev_lanes[0]
                    else:
                        continue
                    lanes_offsets.append((prev_lane, -prev_lane.length))
        return lanes_offsets

    def _table(self, lane_index: LaneIndex) -> list:
        """(vehicle, s on the lane) of every road entity on the lane or a connected segment, in highway-env's
        search order (vehicles, then objects; the first segment a vehicle is on counts)."""
        table = []
        lanes_offsets = self._lanes_offsets(lane_index)
        for v in self.vehicles + self.objects:
            if isinstance(v, Landmark):
                continue
            for search_lane, offset in lanes_offsets:
                s_v, lat_v = search_lane.local_coordinates(v.position)
                if search_lane.on_lane(v.position, s_v, lat_v, margin=1):
                    table.append((v, s_v + offset))
                    break
        return table

    def neighbour_vehicles(self, vehicle, lane_index: LaneIndex = None):
        lane_index = lane_index or vehicle.lane_index
        if self._tables is None or not lane_index:
            return super().neighbour_vehicles(vehicle, lane_index)
        table = self._tables.get(lane_index)
        if table is None:
            table = self._tables[lane_index] = self._table(lane_index)
        s = self.network.get_lane(lane_index).local_coordinates(vehicle.position)[0]
        s_front = s_rear = None
        v_front = v_rear = None
        for v, s_v in table:
            if v is vehicle:
                continue
            if s <= s_v and (s_front is None or s_v <= s_front):
                s_front = s_v
                v_front = v
            if s_v < s and (s_rear is None or s_v > s_rear):
                s_rear = s_v
                v_rear = v
        return v_front, v_rear
