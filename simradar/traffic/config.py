"""Traffic parameters: scenario layout, vehicle classes, ego behaviour, stationary vehicles and scenery.

All lengths in metres, speeds in m/s, times in seconds, radar cross-sections in dBsm.
"""
from __future__ import annotations

from typing import Literal

import pydantic

from typedyaml import StrictModel

Range = tuple[float, float]


def _check_range(value: Range, name: str) -> Range:
    low, high = value
    if low > high:
        raise ValueError(f"{name} range [{low}, {high}] has min > max")
    return value


class VehicleClassConfig(StrictModel):
    """One vehicle class: nuScenes category, share of the traffic, size ranges, paint colours and RCS."""

    category: str = pydantic.Field(pattern=r"^vehicle\.[a-z.]+$")
    share: float = pydantic.Field(ge=0)  # relative frequency in the traffic mix
    width_m: tuple[pydantic.PositiveFloat, pydantic.PositiveFloat]
    length_m: tuple[pydantic.PositiveFloat, pydantic.PositiveFloat]
    height_m: tuple[pydantic.PositiveFloat, pydantic.PositiveFloat]
    rcs_dbsm: float
    rcs_spread_db: float = pydantic.Field(2.0, ge=0)  # std-dev of the per-instance RCS around rcs_dbsm
    colors_rgb: tuple[tuple[int, int, int], ...] = pydantic.Field(min_length=1)

    @pydantic.model_validator(mode="after")
    def _ranges(self) -> "VehicleClassConfig":
        for name in ("width_m", "length_m", "height_m"):
            _check_range(getattr(self, name), name)
        for rgb in self.colors_rgb:
            if not all(0 <= c <= 255 for c in rgb):
                raise ValueError(f"colour {rgb} has a channel outside 0..255")
        return self


_PAINT = ((200, 200, 205), (30, 30, 35), (240, 240, 240), (120, 125, 130), (150, 20, 25), (25, 50, 120), (60, 80, 60))


def _default_classes() -> dict[str, VehicleClassConfig]:
    return {
        "car": VehicleClassConfig(category="vehicle.car", share=0.62, width_m=(1.75, 1.95), length_m=(4.2, 4.9),
                                  height_m=(1.40, 1.55), rcs_dbsm=10.0, colors_rgb=_PAINT),
        "van_suv": VehicleClassConfig(category="vehicle.car", share=0.2, width_m=(1.9, 2.05), length_m=(4.7, 5.4),
                                      height_m=(1.70, 2.00), rcs_dbsm=12.0, colors_rgb=_PAINT),
        "truck": VehicleClassConfig(category="vehicle.truck", share=0.12, width_m=(2.45, 2.55),
                                    length_m=(8.0, 16.5), height_m=(3.2, 4.0), rcs_dbsm=20.0,
                                    colors_rgb=((230, 230, 225), (180, 40, 30), (40, 70, 140), (235, 200, 40))),
        "bus": VehicleClassConfig(category="vehicle.bus.rigid", share=0.06, width_m=(2.5, 2.55),
                                  length_m=(11.0, 13.0), height_m=(3.0, 3.4), rcs_dbsm=20.0,
                                  colors_rgb=((240, 240, 240), (230, 180, 30), (30, 110, 60))),
    }


class EgoConfig(StrictModel):
    """The ego: a nuScenes-like car driven by IDM/MOBIL with a scripted target-speed schedule."""

    width_m: float = pydantic.Field(1.73, gt=0)
    length_m: float = pydantic.Field(4.084, gt=0)
    height_m: float = pydantic.Field(1.56, gt=0)
    lane: int | None = pydantic.Field(None, ge=0)  # start lane index; None = drawn at random
    initial_speed_mps: float = pydantic.Field(22.0, ge=0)
    # Piecewise-constant target speed: (time_s after scene start, target_speed_mps), times increasing.
    speed_schedule: tuple[tuple[pydantic.NonNegativeFloat, pydantic.NonNegativeFloat], ...] = (
        (0.0, 26.0), (6.0, 17.0), (12.0, 30.0))
    accel_max_mps2: float = pydantic.Field(1.5, gt=0)  # when tracking the schedule
    decel_max_mps2: float = pydantic.Field(2.5, gt=0)
    lane_changes: bool = True

    @pydantic.model_validator(mode="after")
    def _schedule(self) -> "EgoConfig":
        times = [t for t, _ in self.speed_schedule]
        if not times or times != sorted(times) or len(set(times)) != len(times):
            raise ValueError("speed_schedule needs at least one entry with strictly increasing times")
        return self


class StopAndGoConfig(StrictModel):
    """Leaders ahead of the ego, one per lane, cycling cruise -> stop -> hold -> go (a stop-and-go wave)."""

    leader_ahead_m: Range = (60.0, 110.0)  # initial distance of the leaders ahead of the ego
    cruise_speed_mps: float = pydantic.Field(9.0, gt=0)
    cruise_s: float = pydantic.Field(5.0, gt=0)
    stop_s: float = pydantic.Field(4.0, gt=0)  # time held at standstill
    decel_mps2: float = pydantic.Field(2.5, gt=0)
    accel_mps2: float = pydantic.Field(1.5, gt=0)


class SceneryConfig(StrictModel):
    """Static roadside objects radars see: guardrails, posts and signs."""

    guardrails: bool = True
    guardrail_offset_m: float = pydantic.Field(0.8, ge=0)  # beyond the outer edge (plus the shoulder on the right)
    guardrail_segment_m: float = pydantic.Field(4.0, gt=0)
    guardrail_height_m: Range = (0.45, 0.75)  # beam bottom, top above the ground
    guardrail_rcs_dbsm: float = 9.0
    post_spacing_m: float = pydantic.Field(4.0, gt=0)
    post_height_m: float = pydantic.Field(0.75, gt=0)
    post_rcs_dbsm: float = 6.0
    sign_spacing_m: float = pydantic.Field(160.0, gt=0)
    sign_rcs_dbsm: float = 15.0
    sign_size_wh_m: tuple[pydantic.PositiveFloat, pydantic.PositiveFloat] = (1.6, 1.2)
    sign_bottom_m: float = pydantic.Field(1.8, ge=0)

    @pydantic.model_validator(mode="after")
    def _ranges(self) -> "SceneryConfig":
        _check_range(self.guardrail_height_m, "guardrail_height_m")
        return self


class SignalConfig(StrictModel):
    """Fixed-time traffic signals at every urban intersection: main street green, all-red, cross green, all-red.

    Each intersection's cycle starts at its own random offset. On red a vehicle stops at the stop line unless it
    would need more than `commit_decel_mps2` to do so (it is then past the point of no return and drives on).
    """

    cycle_s: float = pydantic.Field(40.0, gt=0)
    main_green_s: float = pydantic.Field(18.0, gt=0)
    clearance_s: float = pydantic.Field(2.0, ge=0)  # all-red after each green
    commit_decel_mps2: float = pydantic.Field(3.5, gt=0)
    stop_line_setback_m: float = pydantic.Field(1.0, ge=0)  # from the crosswalk's near edge to the stop line
    # Scene time at which the ego's first signal ahead turns red, drawn in this range (None: a random offset like
    # every other signal). A range that ends a few seconds before the ego arrives makes the ego stop and restart.
    first_red_at_s: Range | None = None

    @pydantic.model_validator(mode="after")
    def _phases(self) -> "SignalConfig":
        if self.first_red_at_s is not None:
            _check_range(self.first_red_at_s, "first_red_at_s")
        cross = self.cycle_s - self.main_green_s - 2 * self.clearance_s
        if cross <= 0:
            raise ValueError(f"cycle_s {self.cycle_s} leaves no cross-street green after main_green_s "
                             f"{self.main_green_s} and 2 x clearance_s {self.clearance_s}")
        return self


class CitySceneryConfig(StrictModel):
    """Static city objects along the main street: building fronts, street lights, signs, signal poles, barriers."""

    sidewalk_width_m: float = pydantic.Field(3.5, ge=0)  # from the kerb to the building fronts
    building_length_m: Range = (12.0, 45.0)
    building_gap_m: Range = (0.0, 8.0)
    building_depth_m: Range = (10.0, 20.0)
    building_height_m: Range = (6.0, 30.0)
    building_rcs_dbsm: float = 25.0
    pole_spacing_m: float = pydantic.Field(30.0, gt=0)  # street lights along each kerb
    pole_height_m: float = pydantic.Field(8.0, gt=0)
    pole_rcs_dbsm: float = 10.0
    sign_spacing_m: float = pydantic.Field(55.0, gt=0)  # traffic signs on posts along each kerb
    sign_rcs_dbsm: float = 12.0
    signal_pole_height_m: float = pydantic.Field(4.5, gt=0)  # one signal pole with a signal head per corner
    signal_rcs_dbsm: float = 8.0
    post_rcs_dbsm: float = 3.0
    barrier_share: float = pydantic.Field(0.15, ge=0, le=1)  # share of kerb blocks lined with Jersey barriers
    barrier_length_m: float = pydantic.Field(3.8, gt=0)
    barrier_rcs_dbsm: float = 8.0
    # Street furniture (city.py: sizes there). RCS at 77 GHz, normal incidence, whole object.
    kerb_segment_m: float = pydantic.Field(10.0, gt=0)  # kerb stones as boxes of this length (0.15 m high)
    kerb_rcs_dbsm: float = 5.0  # per segment: the kerb edge, a long low line target seen at grazing incidence
    tree_spacing_m: float = pydantic.Field(15.0, gt=0)  # street trees (trunks) in tree pits along each kerb
    tree_rcs_dbsm: float = 3.0
    bin_spacing_m: float = pydantic.Field(40.0, gt=0)  # metal litter bins
    bin_rcs_dbsm: float = 5.0
    hydrant_spacing_m: float = pydantic.Field(90.0, gt=0)
    hydrant_rcs_dbsm: float = 3.0
    bollards_per_corner: int = pydantic.Field(3, ge=0)  # steel bollards along the kerb at every street corner
    bollard_rcs_dbsm: float = 2.0
    railing_length_m: float = pydantic.Field(6.0, ge=0)  # pedestrian guard railing along the kerb at every corner
    railing_rcs_dbsm: float = 10.0

    @pydantic.model_validator(mode="after")
    def _ranges(self) -> "CitySceneryConfig":
        for name in ("building_length_m", "building_gap_m", "building_depth_m", "building_height_m"):
            _check_range(getattr(self, name), name)
        if self.building_length_m[0] <= 0 or self.building_depth_m[0] <= 0 or self.building_height_m[0] <= 0 \
                or self.building_gap_m[0] < 0:
            raise ValueError("building sizes must be > 0 and building_gap_m >= 0")
        return self


class UrbanConfig(StrictModel):
    """A straight city street with signalised cross streets, kerb parking and city scenery (scenario 'urban').

    The main street has `TrafficConfig.lanes_count` lanes in the ego's direction and `opposing_lanes_count` the
    other way (0: one-way street); a cross street with one lane each way meets it every `block_length_m`.
    """

    opposing_lanes_count: int = pydantic.Field(1, ge=0, le=3)
    block_length_m: float = pydantic.Field(110.0, gt=0)  # between intersection centres
    first_intersection_ahead_m: float = pydantic.Field(70.0, gt=0)  # of the ego start
    cross_lane_width_m: float = pydantic.Field(3.5, gt=2.0)
    cross_street_length_m: float = pydantic.Field(80.0, gt=0)  # each side, from the main street's centre line
    crosswalk_width_m: float = pydantic.Field(3.0, ge=0)
    cross_vehicles_count: int = pydantic.Field(8, ge=0)  # vehicles on the cross streets near the ego
    # Arrivals per lane at a red light: at the start, each red approach near the ego holds a queue of
    # Poisson(arrival rate x time since the light turned red) stopped vehicles, as if traffic had run before.
    arrival_rate_vps: float = pydantic.Field(0.12, ge=0)
    parking_width_m: float = pydantic.Field(2.4, ge=0)  # kerb-side parking strip, both sides of the main street
    parking_occupancy: float = pydantic.Field(0.7, ge=0, le=1)  # share of kerb slots with a parked vehicle
    parking_gap_m: Range = (0.6, 2.5)  # bumper to bumper between parked vehicles
    parked_classes: dict[str, float] = pydantic.Field(
        default_factory=lambda: {"car": 0.68, "van_suv": 0.22, "truck": 0.10})  # class name -> share
    signals: SignalConfig = SignalConfig()
    scenery: CitySceneryConfig = CitySceneryConfig()

    @pydantic.model_validator(mode="after")
    def _ranges(self) -> "UrbanConfig":
        _check_range(self.parking_gap_m, "parking_gap_m")
        if not self.parked_classes or sum(self.parked_classes.values()) <= 0 or \
                min(self.parked_classes.values()) < 0:
            raise ValueError("parked_classes: shares must be >= 0 and not all zero")
        return self


class TrafficConfig(StrictModel):
    """The traffic of one scene: road layout, moving / stopped / parked vehicles, ego and scenery."""

    scenario: Literal["highway", "merge", "roundabout", "urban"] = "highway"
    lanes_count: int = pydantic.Field(3, ge=1, le=6)
    lane_width_m: float = pydantic.Field(3.75, gt=2.0)
    shoulder_width_m: float = pydantic.Field(3.0, ge=0)  # right hard shoulder (parked vehicles stand on it)
    speed_limit_mps: float = pydantic.Field(33.0, gt=0)
    vehicles_count: int = pydantic.Field(30, ge=0)  # moving traffic vehicles at the start
    density_veh_per_km_lane: float = pydantic.Field(18.0, gt=0)  # sets the span the vehicles are spread over
    ahead_fraction: float = pydantic.Field(0.8, ge=0, le=1)  # share of the span ahead of the ego
    traffic_speed_mps: Range = (20.0, 30.0)  # target speeds drawn per vehicle
    simulation_frequency_hz: float = pydantic.Field(15.0, gt=0, le=200)
    classes: dict[str, VehicleClassConfig] = pydantic.Field(default_factory=_default_classes, min_length=1)
    parked_count: int = pydantic.Field(4, ge=0)  # parked on the shoulder (static, outside highway-env)
    parked_ahead_m: Range = (25.0, 300.0)  # where parked vehicles stand, ahead of the ego start
    stopped_count: int = pydantic.Field(1, ge=0)  # broken-down vehicles standing in the rightmost lane
    stopped_ahead_m: Range = (120.0, 260.0)
    stop_and_go: StopAndGoConfig | None = None
    ego: EgoConfig = EgoConfig()
    scenery: SceneryConfig = SceneryConfig()
    urban: UrbanConfig = UrbanConfig()  # used by scenario 'urban' only
    # Snapshot window around the ego (ego frame): vehicles outside it are left out of snapshots.
    view_ahead_m: float = pydantic.Field(260.0, gt=0)
    view_behind_m: float = pydantic.Field(60.0, ge=0)
    view_lateral_m: float = pydantic.Field(80.0, gt=0)
    scenery_behind_m: float = pydantic.Field(50.0, ge=0)  # road and scenery kept behind the ego start
    scenery_beyond_m: float = pydantic.Field(300.0, ge=0)  # ... and beyond the farthest reachable ego position
    despawn_behind_m: float = pydantic.Field(120.0, gt=0)  # vehicles this far behind the ego are recycled ahead

    @pydantic.model_validator(mode="after")
    def _ranges(self) -> "TrafficConfig":
        for name in ("parked_ahead_m", "stopped_ahead_m", "traffic_speed_mps"):
            _check_range(getattr(self, name), name)
        if self.traffic_speed_mps[0] < 0:
            raise ValueError("traffic_speed_mps must be >= 0")
        if sum(c.share for c in self.classes.values()) <= 0:
            raise ValueError("classes: the shares must not all be zero")
        if self.stop_and_go is not None:
            _check_range(self.stop_and_go.leader_ahead_m, "stop_and_go.leader_ahead_m")
        if self.ego.lane is not None and self.ego.lane >= self.lanes_count:
            raise ValueError(f"ego.lane {self.ego.lane} >= lanes_count {self.lanes_count}")
        if self.scenario == "urban":
            self._check_urban()
        return self

    def _check_urban(self) -> None:
        unknown = sorted(set(self.urban.parked_classes) - set(self.classes))
        if unknown:
            raise ValueError(f"urban.parked_classes names {unknown}, not in classes {sorted(self.classes)}")
        if self.parked_count:
            raise ValueError("parked_count must be 0 for scenario 'urban' (it parks along the kerbs by "
                             "urban.parking_occupancy)")
        if self.scenery.guardrails:
            raise ValueError("scenery.guardrails must be false for scenario 'urban' (city streets have kerbs)")
        u = self.urban
        kerb = max(self.lanes_count, u.opposing_lanes_count) * self.lane_width_m + u.parking_width_m
        if u.cross_street_length_m <= kerb + u.crosswalk_width_m + u.signals.stop_line_setback_m + 10.0:
            raise ValueError(f"urban.cross_street_length_m {u.cross_street_length_m} is too short: the cross streets "
                             f"must reach > 10 m beyond their stop lines ({kerb + u.crosswalk_width_m:.1f} m out)")
        reserved = u.cross_lane_width_m + u.crosswalk_width_m + u.signals.stop_line_setback_m + 8.0
        if u.block_length_m <= 2 * reserved:
            raise ValueError(f"urban.block_length_m {u.block_length_m} leaves no street between intersections "
                             f"(needs > {2 * reserved:.1f} m)")
