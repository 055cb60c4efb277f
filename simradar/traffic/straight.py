"""A highway-env RoadNetwork of straight lanes whose closest-lane look-up is vectorised.

highway-env looks every vehicle's lane up among all lanes at every step (`get_closest_lane_index`, a Python loop);
with a few dozen lanes that loop dominates the urban scenario's traffic cost. The numpy version below returns the
same lane (same distance, same first-minimum tie rule) for StraightLanes.
"""
from __future__ import annotations

import numpy as np
from highway_env.road.lane import StraightLane
from highway_env.road.road import RoadNetwork
from highway_env.utils import wrap_to_pi


class StraightNetwork(RoadNetwork):
    """A RoadNetwork of StraightLanes whose closest-lane look-up is vectorised (same result, same tie order)."""

    def add_lane(self, _from: str, _to: str, lane) -> None:
        super().add_lane(_from, _to, lane)
        self._straight_table = None

    def _table(self):
        table = getattr(self, "_straight_table", None)
        if table is None:
            indexes = [(f, t, i) for f, to in self.graph.items() for t, lanes in to.items() for i in range(len(lanes))]
            lanes = [self.get_lane(i) for i in indexes]
            if not all(type(lane) is StraightLane for lane in lanes):
                raise TypeError("StraightNetwork holds StraightLanes only")
            table = (indexes, np.array([lane.start for lane in lanes], float),
                     np.array([lane.direction for lane in lanes], float),
                     np.array([lane.direction_lateral for lane in lanes], float),
                     np.array([lane.length for lane in lanes], float), np.array([lane.heading for lane in lanes]))
            self._straight_table = table
        return table

    def get_closest_lane_index(self, position, heading=None):
        indexes, start, direction, lateral, length, lane_heading = self._table()
        delta = np.asarray(position, float) - start
        s, r = np.einsum("ij,ij->i", delta, direction), np.einsum("ij,ij->i", delta, lateral)
        distance = np.abs(r) + np.maximum(s - length, 0) + np.maximum(-s, 0)
        if heading is not None:
            distance = distance + np.abs(wrap_to_pi(heading - lane_heading))
        return indexes[int(np.argmin(distance))]
