"""highway-env traffic stepped at its own rate, read out as world snapshots at exact sensor timestamps.

Each step: `road.act()` (IDM/MOBIL decisions), `SimVehicle.govern` (schedules, no reversing), record the states
and inputs, `road.step(dt)`. Only the current step's record is kept; any timestamp inside the step is read from
it exactly (see `kinematics`). Vehicles that fall far behind the ego are recycled ahead with new identities, so
cost and memory stay flat over long episodes.
"""
from __future__ import annotations

import numpy as np
from highway_env.road.road import Road

from simradar.traffic.config import TrafficConfig
from simradar.traffic.kinematics import StepRecord, interpolate_global, rear_axle
from simradar.traffic.roadside import build_road, build_scenery
from simradar.traffic.scenarios import Layout, build_layout, chain_lane_at
from simradar.traffic.vehicles import SimVehicle, SpeedSchedule, VehicleSpec, instance_token, sample_spec
from simradar.world import Boxes, EgoState, RoadGeometry, WorldSnapshot

MIN_SPAWN_GAP_M = 8.0  # bumper-to-bumper gap required when placing a vehicle
RECYCLE_AHEAD_M = (280.0, 420.0)  # where recycled vehicles reappear, ahead of the ego (corridor layouts)
FAR_AWAY_M = 400.0  # non-corridor layouts: vehicles this far from the origin are removed


class TrafficSimulation:
    """One scene of traffic. `snapshot(t)` for non-decreasing t gives the world at exactly t."""

    def __init__(self, config: TrafficConfig, seed: int, start_timestamp_us: int, *, scene_index: int = 0,
                 duration_s: float = 20.0):
        self.config = config
        self.start_timestamp_us = int(start_timestamp_us)
        self._seed, self._scene = int(seed), int(scene_index)
        self._dt_s = 1.0 / config.simulation_frequency_hz
        self._rng = np.random.default_rng([self._seed, self._scene, 0x7AFF1C])
        self._layout: Layout = build_layout(config)
        self._road = Road(self._layout.network, np_random=np.random.RandomState(int(self._rng.integers(2**31))),
                          record_history=False, neighbour_vehicles_connected_lanes=True)
        self._next_index = 0
        self._occupied: list[tuple[int, float, float]] = []  # (chain id, s, length) of placed vehicles
        self.ego = self._spawn_ego()
        self._spawn_stopped()
        self._spawn_leaders()
        self._spawn_traffic()
        self._parked, parked_specs = self._spawn_parked()
        self.parked_ids = frozenset(s.token for s in parked_specs)
        self.road: RoadGeometry = build_road(self._layout.network, config, self._roi(duration_s))
        self.scenery: Boxes = build_scenery(self.road, config.scenery)
        self._step = 0
        self._last_us = self.start_timestamp_us
        self._prepare_step()

    # ---- placement -------------------------------------------------------------------------------------------
    def _token(self) -> str:
        self._next_index += 1
        return instance_token(self._seed, self._scene, self._next_index)

    def _chains(self):
        return self._layout.ego_path + tuple(c for c in self._layout.spawn_chains if c not in self._layout.ego_path)

    def _free(self, chain_id: int, s_m: float, length_m: float) -> bool:
        return all(c != chain_id or abs(s - s_m) > (l + length_m) / 2 + MIN_SPAWN_GAP_M
                   for c, s, l in self._occupied)

    def _place(self, chain_id: int, s_m: float, spec: VehicleSpec, speed: float, target: float,
               schedule: SpeedSchedule | None = None, lane_change: bool = True) -> SimVehicle:
        chain = self._chains()[chain_id]
        index, s_local = chain_lane_at(self._layout.network, chain, s_m)
        lane = self._layout.network.get_lane(index)
        v = SimVehicle(self._road, lane.position(s_local, 0.0), lane.heading_at(s_local), speed, spec, target,
                       schedule, lane_change)
        v.lane_index, v.lane, v.target_lane_index = index, lane, index
        if self._layout.destinations:
            v.plan_route_to(self._layout.ego_destination if not self._road.vehicles else
                            self._layout.destinations[int(self._rng.integers(len(self._layout.destinations)))])
        self._road.vehicles.append(v)
        self._occupied.append((chain_id, s_m, spec.size_wlh_m[1]))
        return v

    def _spawn_ego(self) -> SimVehicle:
        ego_cfg = self.config.ego
        lanes = len(self._layout.ego_path)
        lane = ego_cfg.lane if ego_cfg.lane is not None and ego_cfg.lane < lanes else int(self._rng.integers(lanes))
        spec = VehicleSpec("ego", "vehicle.car", (ego_cfg.width_m, ego_cfg.length_m, ego_cfg.height_m),
                           (255, 255, 255), 10.0)
        times, speeds = zip(*ego_cfg.speed_schedule)
        schedule = SpeedSchedule(times, speeds, ego_cfg.accel_max_mps2, ego_cfg.decel_max_mps2)
        return self._place(lane, self._layout.ego_start_s_m, spec, ego_cfg.initial_speed_mps, max(speeds), schedule,
                           ego_cfg.lane_changes)

    def _ahead(self, span: tuple[float, float]) -> float:
        return self._layout.ego_start_s_m + float(self._rng.uniform(*span))

    def _spawn_stopped(self) -> None:
        right = len(self._layout.ego_path) - 1
        for _ in range(self.config.stopped_count):
            spec = sample_spec(self._rng, self.config.classes, self._token())
            s = self._ahead(self.config.stopped_ahead_m)
            if self._free(right, s, spec.size_wlh_m[1]):
                self._place(right, s, spec, 0.0, 1.0, SpeedSchedule((0.0,), (0.0,), 1.0, 5.0), lane_change=False)

    def _spawn_leaders(self) -> None:
        sg = self.config.stop_and_go
        if sg is None:
            return
        brake_s = sg.cruise_speed_mps / sg.decel_mps2
        period = sg.cruise_s + brake_s + sg.stop_s
        for lane in range(len(self._layout.ego_path)):
            spec = sample_spec(self._rng, self.config.classes, self._token())
            s = self._ahead(sg.leader_ahead_m)
            schedule = SpeedSchedule((0.0, sg.cruise_s), (sg.cruise_speed_mps, 0.0), sg.accel_mps2, sg.decel_mps2,
                                     period, float(self._rng.uniform(0, period)))
            if self._free(lane, s, spec.size_wlh_m[1]):
                self._place(lane, s, spec, sg.cruise_speed_mps, sg.cruise_speed_mps * 1.5, schedule, False)

    def _spawn_traffic(self) -> None:
        cfg, chains = self.config, self._chains()
        n_path = len(self._layout.ego_path)
        span = cfg.vehicles_count / (cfg.density_veh_per_km_lane * len(chains)) * 1000.0
        lo, hi = -(1 - cfg.ahead_fraction) * span, cfg.ahead_fraction * span
        for _ in range(cfg.vehicles_count):
            spec = sample_spec(self._rng, cfg.classes, self._token())
            for _attempt in range(20):
                chain_id = int(self._rng.integers(len(chains)))
                if chain_id < n_path:
                    s = self._layout.ego_start_s_m + float(self._rng.uniform(lo, hi))
                else:
                    length = sum(self._layout.network.get_lane(i).length for i in chains[chain_id])
                    s = float(self._rng.uniform(0.0, length))
                if s >= 0 and self._free(chain_id, s, spec.size_wlh_m[1]):
                    target = float(self._rng.uniform(*cfg.traffic_speed_mps))
                    v = self._place(chain_id, s, spec, 0.9 * target, target)
                    v.randomize_behavior()
                    break

    def _spawn_parked(self) -> tuple[Boxes, list[VehicleSpec]]:
        """Static boxes on the right shoulder of the ego's road (not in highway-env: they block no lane)."""
        chain = self._layout.ego_path[-1]
        centres, yaws, specs = [], [], []
        for _ in range(self.config.parked_count):
            spec = sample_spec(self._rng, self.config.classes, self._token())
            index, s_local = chain_lane_at(self._layout.network, chain, self._ahead(self.config.parked_ahead_m))
            lane = self._layout.network.get_lane(index)
            w = spec.size_wlh_m[0]
            lateral = lane.width_at(s_local) / 2 + max(self.config.shoulder_width_m / 2, w / 2 + 0.3)
            p = lane.position(s_local, lateral)
            centres.append([p[0], -p[1], spec.size_wlh_m[2] / 2])
            yaws.append(-lane.heading_at(s_local) + float(self._rng.normal(0.0, 0.03)))
            specs.append(spec)
        n = len(specs)
        boxes = Boxes(tuple(s.token for s in specs), tuple(s.category for s in specs),
                      np.asarray(centres, float).reshape(n, 3), np.array([s.size_wlh_m for s in specs]).reshape(n, 3),
                      np.asarray(yaws, float), np.zeros((n, 3)), np.zeros(n),
                      np.array([s.color_rgb for s in specs], np.uint8).reshape(n, 3),
                      np.array([s.rcs_dbsm for s in specs], float))
        return boxes, specs

    def _roi(self, duration_s: float):
        if not self._layout.corridor:
            return lambda p: np.ones(len(p), dtype=bool)
        fastest = max([s for _, s in self.config.ego.speed_schedule] + [self.config.ego.initial_speed_mps])
        reach = duration_s * min(fastest, self.config.speed_limit_mps)
        x0 = float(self.ego.position[0])
        lo, hi = x0 - self.config.scenery_behind_m, x0 + reach + self.config.scenery_beyond_m
        return lambda p: (p[:, 0] >= lo) & (p[:, 0] <= hi)

    # ---- stepping --------------------------------------------------------------------------------------------
    def _prepare_step(self) -> None:
        """Decide this step's inputs and record the states they act on."""
        self._road.act()
        t_s = self._step * self._dt_s
        vehicles = self._road.vehicles
        for v in vehicles:
            v.govern(t_s, self._dt_s)
        self._specs = tuple(v.spec for v in vehicles)
        self._record = StepRecord(
            t_s,
            np.array([v.position for v in vehicles], float),
            np.array([v.heading for v in vehicles], float),
            np.array([v.speed for v in vehicles], float),
            np.array([v.action["steering"] for v in vehicles], float),
            np.array([v.LENGTH for v in vehicles], float),
            np.array([v.action["acceleration"] for v in vehicles], float),
        )

    def _advance(self) -> None:
        self._road.step(self._dt_s)
        self._step += 1
        self._recycle()
        self._prepare_step()

    def _recycle(self) -> None:
        """Drop vehicles far behind the ego (or far away); move schedule-free ones ahead as new instances."""
        ego, cfg = self.ego, self.config
        heading = np.array([np.cos(ego.heading), np.sin(ego.heading)])
        keep = [ego]
        for v in self._road.vehicles[1:]:
            behind = float(np.dot(v.position - ego.position, heading)) < -cfg.despawn_behind_m
            gone = (not self._layout.corridor) and float(np.linalg.norm(v.position)) > FAR_AWAY_M
            if not (behind or gone):
                keep.append(v)
            elif self._layout.corridor and v.schedule is None:
                keep.append(self._respawn_ahead(keep))
        self._road.vehicles[:] = keep

    def _respawn_ahead(self, others: list[SimVehicle]) -> SimVehicle:
        cfg = self.config
        spec = sample_spec(self._rng, cfg.classes, self._token())
        lane_id = int(self._rng.integers(len(self._layout.ego_path)))
        x = float(self.ego.position[0]) + float(self._rng.uniform(*RECYCLE_AHEAD_M))
        index, s_local = chain_lane_at(self._layout.network, self._layout.ego_path[lane_id], x - self._chain_x0())
        lane = self._layout.network.get_lane(index)
        target = float(self._rng.uniform(*cfg.traffic_speed_mps))
        v = SimVehicle(self._road, lane.position(s_local, 0.0), lane.heading_at(s_local), 0.9 * target, spec, target)
        v.lane_index, v.lane, v.target_lane_index = index, lane, index
        v.randomize_behavior()
        return v

    def _chain_x0(self) -> float:
        return float(self._layout.network.get_lane(self._layout.ego_path[0][0]).start[0])

    # ---- read-out --------------------------------------------------------------------------------------------
    def snapshot(self, timestamp_us: int) -> WorldSnapshot:
        """The world at exactly `timestamp_us` (>= the previous call's and >= the scene start)."""
        timestamp_us = int(timestamp_us)
        if timestamp_us < self._last_us:
            raise ValueError(f"snapshot timestamps must not decrease: {timestamp_us} < {self._last_us}")
        self._last_us = timestamp_us
        t_s = (timestamp_us - self.start_timestamp_us) * 1e-6
        while t_s >= (self._step + 1) * self._dt_s:
            self._advance()
        rec = self._record
        state = interpolate_global(rec, t_s - rec.time_s)
        ego_pos, ego_vel = rear_axle(state, rec.length_m)
        ego = EgoState(timestamp_us, np.array([ego_pos[0, 0], ego_pos[0, 1], 0.0]), float(state.yaw_rad[0]),
                       np.array([ego_vel[0, 0], ego_vel[0, 1], 0.0]), float(state.yaw_rate_radps[0]),
                       float(rec.acceleration_mps2[0]))
        c, s = np.cos(ego.yaw_global_rad), np.sin(ego.yaw_global_rad)
        rel = state.position_m[1:] - ego_pos[0]
        fwd, left = rel @ np.array([c, s]), rel @ np.array([-s, c])
        cfg = self.config
        inside = (fwd >= -cfg.view_behind_m) & (fwd <= cfg.view_ahead_m) & (np.abs(left) <= cfg.view_lateral_m)
        idx = np.flatnonzero(inside) + 1
        specs = [self._specs[i] for i in idx]
        size = np.array([sp.size_wlh_m for sp in specs], float).reshape(-1, 3)
        n = len(idx)
        moving = Boxes(
            tuple(sp.token for sp in specs), tuple(sp.category for sp in specs),
            np.column_stack([state.position_m[idx], size[:, 2] / 2]).reshape(n, 3), size, state.yaw_rad[idx],
            np.column_stack([state.velocity_mps[idx], np.zeros(n)]).reshape(n, 3), state.yaw_rate_radps[idx],
            np.array([sp.color_rgb for sp in specs], np.uint8).reshape(n, 3),
            np.array([sp.rcs_dbsm for sp in specs], float),
        )
        return WorldSnapshot(timestamp_us, ego, Boxes.concatenate([moving, self._parked]), self.scenery, self.road,
                             self.parked_ids)
