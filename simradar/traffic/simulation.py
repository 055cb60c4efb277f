"""highway-env traffic stepped at its own rate, read out as world snapshots at exact sensor timestamps.

Each step: `road.act()` (IDM/MOBIL decisions), `SimVehicle.govern` (schedules, no reversing), record the states
and inputs, `road.step(dt)`. Only the current step's record is kept; any timestamp inside the step is read from
it exactly (see `kinematics`). Vehicles that fall far behind the ego are recycled ahead with new identities, so
cost and memory stay flat over long episodes.
"""
from __future__ import annotations

import numpy as np

from simradar.traffic.config import TrafficConfig
from simradar.traffic.kinematics import StepRecord, interpolate_global, rear_axle
from simradar.traffic.neighbours import NeighbourRoad
from simradar.traffic.city import city_scenery, plan_kerbs
from simradar.traffic.roadside import build_road, build_scenery
from simradar.traffic.scenarios import Layout, build_layout, chain_lane_at
from simradar.traffic.signals import SignalPlan, SignalRoad
from simradar.traffic.urban import street_road
from simradar.traffic.vehicles import JAM_GAP_M, SimVehicle, SpeedSchedule, VehicleSpec, instance_token, sample_spec
from simradar.world import Boxes, EgoState, RoadGeometry, WorldSnapshot

MIN_SPAWN_GAP_M = 8.0  # bumper-to-bumper gap required when placing a vehicle
RECYCLE_AHEAD_M = (280.0, 420.0)  # where recycled vehicles reappear, ahead of the ego (corridor layouts)
FAR_AWAY_M = 400.0  # non-corridor layouts: vehicles this far from the origin are removed
RESPAWN_ATTEMPTS = 5  # tries to find room for a recycled vehicle
# Urban: cross-street traffic at the start (intersections this far behind / ahead of the ego), where recycled
# cross vehicles reappear (intersections ahead) and how far into their cross street.
CROSS_BEHIND_M, CROSS_AHEAD_M = 40.0, 260.0
CROSS_RESPAWN_M, CROSS_RESPAWN_SPAN_M = (60.0, 300.0), 25.0
STOP_GAP_M = 1.0  # a queue's first vehicle stops this far before the stop line
EMPTY_SLOT_M = 6.0  # kerb length of an empty parking slot
PARKED_KERB_GAP_M = 0.25  # at most, between a parked vehicle's side and the kerb


class TrafficSimulation:
    """One scene of traffic. `snapshot(t)` for non-decreasing t gives the world at exactly t."""

    def __init__(self, config: TrafficConfig, seed: int, start_timestamp_us: int, *, scene_index: int = 0,
                 duration_s: float = 20.0):
        self.config = config
        self.start_timestamp_us = int(start_timestamp_us)
        self._seed, self._scene = int(seed), int(scene_index)
        self._dt_s = 1.0 / config.simulation_frequency_hz
        self._rng = np.random.default_rng([self._seed, self._scene, 0x7AFF1C])
        self._reach_m = self._reach(duration_s)
        self._layout: Layout = build_layout(config, self._reach_m)
        road_rng = np.random.RandomState(int(self._rng.integers(2**31)))
        if self._layout.stop_lines:
            street, signals = self._layout.street, config.urban.signals
            offsets = self._rng.uniform(0.0, signals.cycle_s, len(street.intersections_x_m))
            if signals.first_red_at_s is not None:  # phase = main_green_s (red starts) at that time
                first = int(np.searchsorted(street.intersections_x_m, street.stop_offset_m))
                offsets[first] = (signals.main_green_s - self._rng.uniform(*signals.first_red_at_s)) % signals.cycle_s
            plan = SignalPlan(signals, offsets)
            self._road = SignalRoad(self._layout.network, self._layout.stop_lines, plan, np_random=road_rng,
                                    record_history=False, neighbour_vehicles_connected_lanes=True)
        else:
            self._road = NeighbourRoad(self._layout.network, np_random=road_rng, record_history=False,
                                       neighbour_vehicles_connected_lanes=True)
        self._next_index = 0
        self._occupied: list[tuple[int, float, float]] = []  # (chain id, s, length) of placed vehicles
        self.ego = self._spawn_ego()
        self._spawn_stopped()
        self._spawn_leaders()
        self._spawn_queues()
        self._spawn_traffic()
        self._spawn_cross(config.urban.cross_vehicles_count if self._layout.cross_chains else 0)
        if self._layout.street is None:
            self._parked, parked_specs = self._spawn_parked()
            self.road: RoadGeometry = build_road(self._layout.network, config, self._roi())
            self.scenery: Boxes = build_scenery(self.road, config.scenery)
        else:
            self._parked, parked_specs, self.road, self.scenery = self._build_city()
        self.parked_ids = frozenset(s.token for s in parked_specs)
        self._step = 0
        self._last_us = self.start_timestamp_us
        self._prepare_step()

    # ---- placement -------------------------------------------------------------------------------------------
    def _token(self) -> str:
        self._next_index += 1
        return instance_token(self._seed, self._scene, self._next_index)

    def _chains(self):
        """Chains the traffic is spread over: the ego path's, then the other spawn chains."""
        return self._layout.ego_path + tuple(c for c in self._layout.spawn_chains if c not in self._layout.ego_path)

    def _all_chains(self):
        """`_chains()` followed by the cross-street chains (urban)."""
        return self._chains() + self._layout.cross_chains

    def _along_s(self, chain: tuple, x_m: float) -> float:
        """Chain distance of the point of a single-segment chain level with highway-env x = `x_m`."""
        lane = self._layout.network.get_lane(chain[0])
        return float(lane.local_coordinates(np.array([x_m, lane.position(0.0, 0.0)[1]]))[0])

    def _free(self, chain_id: int, s_m: float, length_m: float, gap_m: float = MIN_SPAWN_GAP_M) -> bool:
        return all(c != chain_id or abs(s - s_m) > (l + length_m) / 2 + gap_m for c, s, l in self._occupied)

    def _place(self, chain_id: int, s_m: float, spec: VehicleSpec, speed: float, target: float,
               schedule: SpeedSchedule | None = None, lane_change: bool = True) -> SimVehicle:
        chain = self._all_chains()[chain_id]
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
                elif self._layout.spawn_along:
                    s = self._along_s(chains[chain_id], float(self.ego.position[0]) + float(self._rng.uniform(lo, hi)))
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
        return _parked_boxes(specs, centres, yaws), specs

    def _spawn_queues(self) -> None:
        """Stopped queues behind the red stop lines near the ego at the start (urban; see arrival_rate_vps)."""
        if not self._layout.stop_lines:
            return
        chain_of = {chain[0]: i for i, chain in enumerate(self._all_chains())}
        street, x_ego, plan = self._layout.street, float(self.ego.position[0]), self._road.plan
        for stop in self._layout.stop_lines:
            xc = street.intersections_x_m[stop.intersection]
            red_s = plan.red_for_s(stop.intersection, stop.group, 0.0)
            if not (-CROSS_BEHIND_M <= xc - x_ego <= CROSS_AHEAD_M) or red_s <= 0:
                continue
            chain_id = chain_of[stop.lane_index]
            front_m = stop.s_m - STOP_GAP_M
            for _ in range(int(self._rng.poisson(self.config.urban.arrival_rate_vps * red_s))):
                spec = sample_spec(self._rng, self.config.classes, self._token())
                s = front_m - spec.size_wlh_m[1] / 2
                if s < 0 or not self._free(chain_id, s, spec.size_wlh_m[1], JAM_GAP_M / 2):
                    break
                self._place(chain_id, s, spec, 0.0, float(self._rng.uniform(*self.config.traffic_speed_mps)))
                front_m = s - spec.size_wlh_m[1] / 2 - JAM_GAP_M

    def _spawn_cross(self, count: int) -> None:
        """`count` vehicles on the cross streets of the intersections near the ego (urban)."""
        if not count:
            return
        street, x_ego = self._layout.street, float(self.ego.position[0])
        near = [k for k, xc in enumerate(street.intersections_x_m) if -CROSS_BEHIND_M <= xc - x_ego <= CROSS_AHEAD_M]
        first, n_int = len(self._chains()), len(street.intersections_x_m)
        for _ in range(count if near else 0):
            spec = sample_spec(self._rng, self.config.classes, self._token())
            for _attempt in range(20):
                chain_id = first + near[int(self._rng.integers(len(near)))] + n_int * int(self._rng.integers(2))
                s = float(self._rng.uniform(0.0, 2 * street.cross_length_m))
                if self._free(chain_id, s, spec.size_wlh_m[1]):
                    target = float(self._rng.uniform(*self.config.traffic_speed_mps))
                    self._place(chain_id, s, spec, 0.9 * target, target).randomize_behavior()
                    break

    def _build_city(self) -> tuple[Boxes, list[VehicleSpec], RoadGeometry, Boxes]:
        """Kerb parking, the painted street and the city scenery inside the region of interest (urban)."""
        cfg, street = self.config, self._layout.street
        x_lo, x_hi = self._roi_x()
        kerbs = plan_kerbs(street, self._rng, x_lo, x_hi, cfg.urban.scenery.barrier_share)
        parked = {name: cfg.classes[name].model_copy(update={"share": share})
                  for name, share in cfg.urban.parked_classes.items()}
        specs, centres, yaws = [], [], []
        for kerb in (k for k in kerbs if not k.closed):
            x = kerb.x_from_m + float(self._rng.uniform(0.0, 2.0))
            while x < kerb.x_to_m:
                if self._rng.random() >= cfg.urban.parking_occupancy:
                    x += EMPTY_SLOT_M
                    continue
                spec = sample_spec(self._rng, parked, self._token())
                w, length, h = spec.size_wlh_m
                if x + length > kerb.x_to_m:
                    break
                gap = float(np.clip((street.parking_width_m - w) / 2, 0.0, PARKED_KERB_GAP_M))
                y = street.kerb_y_m(kerb.side) - kerb.side * (w / 2 + gap)
                centres.append([x + length / 2, -y, h / 2])
                yaws.append((0.0 if kerb.side > 0 else -np.pi) + float(self._rng.normal(0.0, 0.02)))
                specs.append(spec)
                x += length + float(self._rng.uniform(*cfg.urban.parking_gap_m))
        scenery, walls = city_scenery(street, cfg.urban.scenery, kerbs, self._rng, x_lo, x_hi)
        painted = street_road(street, x_lo, x_hi)
        road = RoadGeometry(painted.surface_polygons_global_m, painted.markings, wall_lines_global_m=walls)
        return _parked_boxes(specs, centres, yaws), specs, road, scenery

    def _reach(self, duration_s: float) -> float:
        """How far the ego can drive in `duration_s` (its fastest scheduled speed, capped by the speed limit)."""
        fastest = max([s for _, s in self.config.ego.speed_schedule] + [self.config.ego.initial_speed_mps])
        return duration_s * min(fastest, self.config.speed_limit_mps)

    def _roi_x(self) -> tuple[float, float]:
        x0 = float(self.ego.position[0])
        return x0 - self.config.scenery_behind_m, x0 + self._reach_m + self.config.scenery_beyond_m

    def _roi(self):
        if not self._layout.corridor:
            return lambda p: np.ones(len(p), dtype=bool)
        lo, hi = self._roi_x()
        return lambda p: (p[:, 0] >= lo) & (p[:, 0] <= hi)

    # ---- stepping --------------------------------------------------------------------------------------------
    def _prepare_step(self) -> None:
        """Decide this step's inputs and record the states they act on."""
        t_s = self._step * self._dt_s
        if isinstance(self._road, SignalRoad):
            self._road.time_s = t_s
        self._road.act()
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
        """Drop vehicles far behind the ego, far away or past the end of a cross street; move schedule-free ones
        ahead as new instances (where there is room)."""
        ego, cfg = self.ego, self.config
        heading = np.array([np.cos(ego.heading), np.sin(ego.heading)])
        keep = [ego]
        for v in self._road.vehicles[1:]:
            behind = float(np.dot(v.position - ego.position, heading)) < -cfg.despawn_behind_m
            gone = (not self._layout.corridor) and float(np.linalg.norm(v.position)) > FAR_AWAY_M
            cross = self._is_cross(v)
            if cross and not behind:
                behind = abs(float(v.position[1])) > self._layout.street.cross_length_m
            if not (behind or gone):
                keep.append(v)
                continue
            if isinstance(self._road, SignalRoad):
                self._road.forget(v)
            if self._layout.corridor and v.schedule is None:
                new = self._respawn_cross(keep) if cross else self._respawn_ahead(keep)
                if new is not None:
                    keep.append(new)
        self._road.vehicles[:] = keep

    def _is_cross(self, v: SimVehicle) -> bool:
        return bool(self._layout.cross_chains) and v.lane_index[0].startswith("c")

    def _room(self, others: list[SimVehicle], index, s_local: float, length_m: float) -> bool:
        """No vehicle of `others` on lane `index` within a spawn gap of a new one at `s_local`."""
        lane = self._layout.network.get_lane(index)
        return all(o.lane_index != index or abs(float(lane.local_coordinates(o.position)[0]) - s_local)
                   > (o.LENGTH + length_m) / 2 + MIN_SPAWN_GAP_M for o in others)

    def _respawn_ahead(self, others: list[SimVehicle]) -> SimVehicle | None:
        cfg = self.config
        spec = sample_spec(self._rng, cfg.classes, self._token())
        chains = self._chains() if self._layout.spawn_along else self._layout.ego_path
        for _attempt in range(RESPAWN_ATTEMPTS):
            lane_id = int(self._rng.integers(len(chains)))
            x = float(self.ego.position[0]) + float(self._rng.uniform(*RECYCLE_AHEAD_M))
            if lane_id < len(self._layout.ego_path):
                index, s_local = chain_lane_at(self._layout.network, chains[lane_id], x - self._chain_x0())
            else:
                index, s_local = chains[lane_id][0], self._along_s(chains[lane_id], x)
            if self._room(others, index, s_local, spec.size_wlh_m[1]):
                return self._drive_in(index, s_local, spec)
        return None

    def _respawn_cross(self, others: list[SimVehicle]) -> SimVehicle | None:
        """A new vehicle at the start of a cross street ahead of the ego, if one has room."""
        street = self._layout.street
        x_ego = float(self.ego.position[0])
        ahead = [k for k, xc in enumerate(street.intersections_x_m) if CROSS_RESPAWN_M[0] <= xc - x_ego
                 <= CROSS_RESPAWN_M[1]]
        if not ahead:
            return None
        spec = sample_spec(self._rng, self.config.classes, self._token())
        n_int = len(street.intersections_x_m)
        chain = self._layout.cross_chains[ahead[int(self._rng.integers(len(ahead)))] + n_int * int(
            self._rng.integers(2))]
        s_local = float(self._rng.uniform(0.0, CROSS_RESPAWN_SPAN_M))
        if not self._room(others, chain[0], s_local, spec.size_wlh_m[1]):
            return None
        return self._drive_in(chain[0], s_local, spec)

    def _drive_in(self, index, s_local: float, spec: VehicleSpec) -> SimVehicle:
        lane = self._layout.network.get_lane(index)
        target = float(self._rng.uniform(*self.config.traffic_speed_mps))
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
        parked = self._parked
        if self._layout.street is not None:  # urban kerbs hold dozens of parked vehicles: keep those in the window
            rel = parked.center_global_m[:, :2] - ego_pos[0]
            fwd, left = rel @ np.array([c, s]), rel @ np.array([-s, c])
            parked = parked.take((fwd >= -cfg.view_behind_m) & (fwd <= cfg.view_ahead_m)
                                 & (np.abs(left) <= cfg.view_lateral_m))
        return WorldSnapshot(timestamp_us, ego, Boxes.concatenate([moving, parked]), self.scenery, self.road,
                             self.parked_ids)


def _parked_boxes(specs: list[VehicleSpec], centres: list, yaws: list) -> Boxes:
    """Static vehicle boxes (global frame) of parked vehicles."""
    n = len(specs)
    return Boxes(tuple(s.token for s in specs), tuple(s.category for s in specs),
                 np.asarray(centres, float).reshape(n, 3), np.array([s.size_wlh_m for s in specs]).reshape(n, 3),
                 np.asarray(yaws, float), np.zeros((n, 3)), np.zeros(n),
                 np.array([s.color_rgb for s in specs], np.uint8).reshape(n, 3),
                 np.array([s.rcs_dbsm for s in specs], float))
