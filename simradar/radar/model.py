"""The analytic ARS 408-21 style radar: one `WorldSnapshot` in, one `RadarSweep` (pcd fields + exact truth) out.

Steps (global frame unless named): 1. sensor pose and velocity from the ego and the mount; 2. scatterers on
vehicles and scenery (building facades get their own point budget, facades and kerbs a weak aspect loss; scenery
boxes that cannot reach a FOV zone or its side lobes are culled first); 3. FOV zones and side lobes in the radar
frame, azimuth and elevation; 4. 3D line of sight through vehicle bodies (above their ground clearance): a hidden
point, on a vehicle or on scenery, may return under the blocker (kind 4), else it is dropped. Then, once per scan
(far and near: each has its own detector and cluster list, so a target inside both is reported twice): 5. exact
Doppler; 6. radar equation with the two-ray ground multipath factor + Swerling I; 7. multipath ghosts of vehicle
detections mirrored across guardrails and building facades (`RoadGeometry.wall_lines_global_m`), false alarms;
8. one cluster per resolved range-azimuth-Doppler peak. The cluster cap over the lists, near first
(`detection.capped_lists`); 9. noise, quantisation and ARS 408 fields (quality states from SNR, RCS, side lobe,
near-scan range and unresolved neighbours of the same scan, `fields.py`); the lists one after the other (near,
far), each sorted by measured range, ids 0..N-1, as in real nuScenes pcds.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simradar.geometry import RigidTransform, rigid_point_velocity
from simradar.object_cache import once_per_object
from simradar.radar import artefacts, detection, doppler, fields, scatterers, visibility
from simradar.radar.config import RadarConfig
from simradar.world import KIND_CLUTTER, KIND_GHOST, KIND_SCENERY, KIND_UNDERBODY, KIND_VEHICLE, Boxes, WorldSnapshot

MOVING_SPEED_MPS = 0.2  # a body faster than this in the world is `moving`
BUILDING_CATEGORY = "static.building"  # scenery whose facades get `max_points_per_building` points
# Rough extended surfaces scatter diffusely (windows, frames and doors of a facade; the chipped edge and stone joints
# of a kerb seen at grazing incidence): their face points take the weak `building_aspect_exponent`.
ROUGH_CATEGORIES = frozenset({BUILDING_CATEGORY, "static.kerb"})

radial_velocity_mps = doppler.radial_velocity_mps


@dataclass(frozen=True)
class RadarSweep:
    """One radar sweep: nuScenes pcd fields and, aligned row by row, the exact truth of every detection."""

    timestamp_us: int
    fields: np.ndarray  # (N,) structured, fields.RADAR_DTYPE (the 18 nuScenes fields in pcd order)
    position_radar_m: np.ndarray  # (N, 3) true scatterer point before noise, radar frame (true z)
    position_global_m: np.ndarray  # (N, 3) the same point in the global frame
    radial_velocity_mps: np.ndarray  # (N,) true radial velocity relative to the moving sensor
    radial_velocity_comp_mps: np.ndarray  # (N,) true ego-compensated radial velocity
    kind: np.ndarray  # (N,) uint8 simradar.world KIND_*
    instance_token: np.ndarray  # (N,) str: vehicle token for kinds 0 and 4, else ''
    body_id: np.ndarray  # (N,) str: vehicle token or 'scenery/...' id; '' for clutter and ghosts
    moving: np.ndarray  # (N,) bool: the body (a ghost's: its source) moves faster than 0.2 m/s in the world
    point_velocity_global_mps: np.ndarray  # (N, 3) true velocity of the scatterer point (ghost: mirrored)
    body_velocity_global_mps: np.ndarray  # (N, 3) velocity of the body's box centre (ghost: mirrored; clutter 0)
    body_yaw_rate_radps: np.ndarray  # (N,) yaw rate of the body (ghost: mirrored sense; clutter 0)
    snr_db: np.ndarray  # (N,) mean SNR of the detection from the radar equation
    scan_index: np.ndarray  # (N,) int8 index into `RadarConfig.scan_order` of the scan (cluster list) that saw it
    sensor_position_global_m: np.ndarray  # (3,)
    sensor_yaw_global_rad: float
    sensor_velocity_global_mps: np.ndarray  # (3,) velocity of the radar itself, including omega_ego x r

    def __len__(self) -> int:
        return len(self.kind)


@dataclass(frozen=True)
class _Points:
    """Candidate detections being assembled (struct of arrays)."""

    position_global_m: np.ndarray
    point_velocity_global_mps: np.ndarray
    body_velocity_global_mps: np.ndarray
    body_yaw_rate_radps: np.ndarray
    rcs_dbsm: np.ndarray
    kind: np.ndarray
    body: np.ndarray  # index into snapshot.all_boxes, -1 for none

    def take(self, idx: np.ndarray) -> "_Points":
        """The points at integer or boolean `idx` (a mask is turned into indices once, not once per field)."""
        idx = np.flatnonzero(idx) if idx.dtype == bool else idx
        return _Points(self.position_global_m[idx], self.point_velocity_global_mps[idx],
                       self.body_velocity_global_mps[idx], self.body_yaw_rate_radps[idx], self.rcs_dbsm[idx],
                       self.kind[idx], self.body[idx])

    @staticmethod
    def concatenate(parts: "list[_Points]") -> "_Points":
        return _Points(*(np.concatenate([getattr(p, f) for p in parts]) for f in _Points.__dataclass_fields__))


@once_per_object
def _scenery_constants(scenery: Boxes) -> tuple[scatterers.BoxShape, np.ndarray, np.ndarray]:
    """What the scatterers need of a scene's static scenery: `scatterers.box_shape(scenery)`, (N,) bool building
    and (N,) bool rough (ROUGH_CATEGORIES), once per Boxes object (read-only)."""
    shape = scatterers.box_shape(scenery)
    building = np.array([c == BUILDING_CATEGORY for c in scenery.category], dtype=bool)
    rough = np.array([c in ROUGH_CATEGORIES for c in scenery.category], dtype=bool)
    for a in (*(getattr(shape, f) for f in shape.__dataclass_fields__), building, rough):
        a.flags.writeable = False
    return shape, building, rough


def _within_zones(boxes: Boxes, global_to_radar: RigidTransform, radar: RadarConfig) -> np.ndarray:
    """(N,) bool: the box's footprint circle meets a field-of-view zone. Every scatterer of a box lies in its
    footprint, so boxes outside this test cannot give a point inside the field of view (a conservative cull)."""
    centre = global_to_radar.apply(boxes.center_global_m)
    range_m, azimuth = np.hypot(centre[:, 0], centre[:, 1]), np.abs(np.arctan2(centre[:, 1], centre[:, 0]))
    radius_m = 0.5 * np.hypot(boxes.size_wlh_m[:, 0], boxes.size_wlh_m[:, 1])
    spread = np.arcsin(np.clip(radius_m / np.maximum(range_m, 1e-9), 0.0, 1.0))  # half-angle the circle subtends
    touches = range_m <= radius_m  # the sensor is inside the circle
    for zone in radar.fov_zones:
        edge = np.radians(zone.half_angle_deg + radar.sidelobe_margin_deg)
        touches |= (range_m - radius_m <= zone.max_range_m) & (azimuth - spread <= edge)
    return touches


def _surface_points(
    snapshot: WorldSnapshot, radar: RadarConfig, sensor_global: np.ndarray, global_to_radar: RigidTransform, rng
) -> _Points:
    """Scatterers of vehicles then scenery (only boxes that can reach the field of view), with true point and
    body velocities."""
    boxes = snapshot.all_boxes
    n_veh = len(snapshot.vehicles)
    cell = np.radians(radar.azimuth_cell_deg)
    common = dict(
        sensor_position_global_m=sensor_global, azimuth_cell_rad=cell, rcs_spread_db=radar.scatterer_rcs_spread_db,
        corner_gain_db=radar.corner_gain_db, height_fraction=radar.scatterer_height_fraction, rng=rng,
    )
    veh = scatterers.box_scatterers(snapshot.vehicles, point_spacing_m=radar.vehicle_point_spacing_m,
                                    max_points_per_box=radar.max_points_per_vehicle,
                                    face_aspect_exponent=radar.face_aspect_exponent, **common)
    reach = np.flatnonzero(_within_zones(snapshot.scenery, global_to_radar, radar))
    shape, building, rough = _scenery_constants(snapshot.scenery)
    shape, building, rough = shape.take(reach), building[reach], rough[reach]
    sce = scatterers.box_scatterers(
        snapshot.scenery.take(reach), point_spacing_m=radar.scenery_point_spacing_m,
        max_points_per_box=np.where(building, radar.max_points_per_building, radar.max_points_per_scenery),
        face_aspect_exponent=np.where(rough, radar.building_aspect_exponent, radar.face_aspect_exponent),
        shape=shape, **common)
    body = np.concatenate([veh.box_index, reach[sce.box_index] + n_veh]).astype(int)
    pos = np.concatenate([veh.position_global_m, sce.position_global_m])
    kind = np.concatenate([np.full(len(veh), KIND_VEHICLE), np.full(len(sce), KIND_SCENERY)]).astype(np.uint8)
    vel_c, w = boxes.velocity_global_mps[body], boxes.yaw_rate_radps[body]
    vel_p = rigid_point_velocity(pos, boxes.center_global_m[body], vel_c, w)
    return _Points(pos, vel_p, vel_c, w, np.concatenate([veh.rcs_dbsm, sce.rcs_dbsm]), kind, body)



def _ghosts(pts: _Points, snapshot: WorldSnapshot, radar: RadarConfig, s_pos: np.ndarray, snr_of, rng):
    """Detected multipath images of a share of the vehicle detections `pts`, mirrored across the nearest mirror line:
    a guardrail or a building facade (`wall_lines_global_m`, where the road geometry has them); with their SNR,
    side-lobe flag and zone (`snr_of`)."""
    src = np.flatnonzero((pts.kind == KIND_VEHICLE) & (rng.random(len(pts.kind)) < radar.ghost_probability))
    mirrors = tuple(snapshot.road.guardrail_lines_global_m) + tuple(getattr(snapshot.road, "wall_lines_global_m", ()))
    g_pos, (g_vel, g_body_vel), ok = artefacts.mirror_across_guardrails(
        pts.position_global_m[src], (pts.point_velocity_global_mps[src], pts.body_velocity_global_mps[src]),
        mirrors, s_pos, radar.ghost_max_guardrail_distance_m)
    src, g_pos, g_vel, g_body_vel = src[ok], g_pos[ok], g_vel[ok], g_body_vel[ok]
    ghosts = _Points(g_pos, g_vel, g_body_vel, -pts.body_yaw_rate_radps[src], pts.rcs_dbsm[src] - radar.ghost_loss_db,
                     np.full(len(src), KIND_GHOST, np.uint8), pts.body[src])
    g_snr, g_side, g_zone = snr_of(ghosts)
    seen = detection.detect(g_snr, radar, rng)
    return ghosts.take(seen), g_snr[seen], g_side[seen], g_zone[seen]


def _clutter(radar: RadarConfig, radar_to_global, s_pos: np.ndarray, scan: str, rng):
    """False alarms of one scan, with their SNR, side-lobe flag and zone: their point velocity is chosen so that its
    radial part is the apparent compensated one."""
    cl = artefacts.clutter(radar, rng, scan)
    pos = radar_to_global.apply(cl.position_radar_m)
    vel = doppler.line_of_sight(pos, s_pos) * cl.radial_velocity_comp_mps[:, None]
    k = len(pos)
    points = _Points(pos, vel, np.zeros((k, 3)), np.zeros(k), cl.rcs_dbsm, np.full(k, KIND_CLUTTER, np.uint8),
                     np.full(k, -1))
    r, az = detection.range_azimuth(cl.position_radar_m)
    _, side, zone = detection.beam(r, az, radar, detection.elevation_rad(cl.position_radar_m), scan)
    return points, detection.snr_db(cl.rcs_dbsm, r, detection.beam_gain_db(r, az, radar, scan=scan), radar), side, zone


def _one_cluster_per_cell(points: _Points, snr: np.ndarray, zone: np.ndarray, radar: RadarConfig, global_to_radar,
                          s_pos, s_vel) -> np.ndarray:
    """(N,) bool: the detections of one scan (`zone`: the zone that saw each) that are peaks of their own
    (`detection.resolved_peaks`, the zones' resolution cells); all of them when `radar.resolve_peaks` is off."""
    if not radar.resolve_peaks:
        return np.ones(len(snr), dtype=bool)
    rr, aa = detection.range_azimuth(global_to_radar.apply(points.position_global_m))
    zone = np.clip(zone, 0, None)
    v_rel = doppler.radial_velocity_mps(points.position_global_m, points.point_velocity_global_mps, s_pos, s_vel)
    cells = np.array([[z.range_resolution_m, np.radians(z.azimuth_resolution_deg)] for z in radar.fov_zones])
    return detection.resolved_peaks(rr, aa, v_rel, snr, cells[zone, 0], cells[zone, 1], radar.doppler_resolution_mps)


def simulate_sweep(snapshot: WorldSnapshot, radar: RadarConfig, rng: np.random.Generator) -> RadarSweep:
    """Simulate the radar sweep at `snapshot.timestamp_us`; randomness only from `rng`."""
    # 1. radar -> ego -> global; the sensor's own velocity (rigid on the ego).
    radar_to_global = snapshot.ego.pose.compose(radar.extrinsic)
    global_to_radar = radar_to_global.inverse()
    s_pos = radar_to_global.translation_m
    s_vel = doppler.sensor_velocity_global_mps(snapshot.ego, s_pos)
    boxes = snapshot.all_boxes
    n_veh = len(snapshot.vehicles)

    # 2-3. scatterers inside the field of view.
    pts = _surface_points(snapshot, radar, s_pos, global_to_radar, rng)
    p_radar = global_to_radar.apply(pts.position_global_m)
    r, az = detection.range_azimuth(p_radar)
    pts = pts.take(np.isfinite(detection.beam(r, az, radar, detection.elevation_rad(p_radar))[0]))

    # 4. line of sight; under-body returns of hidden points (vehicles and scenery alike: the path under the blocker
    #    does not depend on what stands behind it).
    own = np.where(pts.kind == KIND_VEHICLE, pts.body, -1)
    hidden = visibility.hidden_by_vehicles(pts.position_global_m, own, s_pos, snapshot.vehicles,
                                          radar.vehicle_ground_clearance_m)
    underbody = hidden & (rng.random(len(hidden)) < radar.underbody_probability)
    kind = np.where(underbody, KIND_UNDERBODY, pts.kind).astype(np.uint8)
    rcs = np.where(underbody, pts.rcs_dbsm - radar.underbody_loss_db, pts.rcs_dbsm)
    if radar.underbody_path == "ground_bounce":
        under = np.flatnonzero(underbody)
        rcs[under] -= visibility.underbody_path_loss_db(
            pts.position_global_m[under], own[under], s_pos, snapshot.vehicles, radar.vehicle_ground_clearance_m,
            radar.ground_reflection_coefficient, radar.underbody_floor_reflection)
    pts = _Points(pts.position_global_m, pts.point_velocity_global_mps, pts.body_velocity_global_mps,
                  pts.body_yaw_rate_radps, rcs, kind, pts.body).take(~hidden | underbody)

    # 5-8, scan by scan (each has its own detector and cluster list): radar equation (main or side lobe, elevation
    # beam, two-ray ground factor) and detection of the surface points; multipath ghosts of its vehicle detections;
    # false alarms; one cluster per resolved peak. Then the cap over the lists (near first).
    def geometry_of(points: _Points) -> tuple[np.ndarray, ...]:
        """(N,) range, azimuth, two-ray ground factor in dB and elevation of `points`: the same in every scan."""
        p = global_to_radar.apply(points.position_global_m)
        rr, aa = detection.range_azimuth(p)
        ground = detection.ground_multipath_db(rr, float(s_pos[2]), points.position_global_m[:, 2], radar)
        if radar.underbody_path == "ground_bounce":  # no direct ray to interfere with: the bounce is in its RCS
            ground[points.kind == KIND_UNDERBODY] = 0.0
        return rr, aa, ground, detection.elevation_rad(p)

    def snr_of(points: _Points, scan: str, geometry=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(N,) SNR in dB, (N,) side-lobe flag and (N,) zone of `points` in one scan (`detection.beam`);
        `geometry`: `geometry_of(points)` where the caller has it."""
        rr, aa, ground, elevation = geometry_of(points) if geometry is None else geometry
        gain, side, zone = detection.beam(rr, aa, radar, elevation, scan)
        return detection.snr_db(points.rcs_dbsm, rr, gain + ground, radar), side, zone

    lists, list_snr, list_side, list_zone, list_index = [], [], [], [], []
    surface_geometry = geometry_of(pts)  # the surface points are the same in both scans
    for k, scan in enumerate(radar.scan_order):
        snr, side, zone = snr_of(pts, scan, surface_geometry)
        seen = detection.detect(snr, radar, rng)
        detected = pts.take(seen)
        ghosts, g_snr, g_side, g_zone = _ghosts(detected, snapshot, radar, s_pos, lambda g: snr_of(g, scan), rng)
        clutter, c_snr, c_side, c_zone = _clutter(radar, radar_to_global, s_pos, scan, rng)
        found = _Points.concatenate([detected, ghosts, clutter])
        found_snr, found_zone = np.concatenate([snr[seen], g_snr, c_snr]), np.concatenate([zone[seen], g_zone, c_zone])
        peak = _one_cluster_per_cell(found, found_snr, found_zone, radar, global_to_radar, s_pos, s_vel)
        lists.append(found.take(peak))
        list_snr.append(found_snr[peak])
        list_side.append(np.concatenate([side[seen], g_side, c_side])[peak])
        list_zone.append(found_zone[peak])
        list_index.append(np.full(int(peak.sum()), k))
    allp = _Points.concatenate(lists)
    all_snr, sidelobe, zone, list_index = (np.concatenate(x) for x in (list_snr, list_side, list_zone, list_index))
    keep = detection.capped_lists(list_index, all_snr, radar.max_detections)
    allp = allp.take(keep)
    all_snr, sidelobe, zone, list_index = (x[keep] for x in (all_snr, sidelobe, zone, list_index))

    # 9. truth, measurement, fields; the lists in scan order, each sorted by measured range.
    pos_radar = global_to_radar.apply(allp.position_global_m)
    v_rel = doppler.radial_velocity_mps(allp.position_global_m, allp.point_velocity_global_mps, s_pos, s_vel)
    v_comp = doppler.radial_velocity_mps(allp.position_global_m, allp.point_velocity_global_mps, s_pos, np.zeros(3))
    meas = artefacts.measure(pos_radar, v_rel, allp.rcs_dbsm, radar, rng)
    order = np.lexsort((np.hypot(meas.x_m, meas.y_m), list_index))
    allp = allp.take(order)
    all_snr, pos_radar, list_index, sidelobe, zone = (x[order] for x in (all_snr, pos_radar, list_index, sidelobe, zone))
    v_rel, v_comp = v_rel[order], v_comp[order]
    meas = artefacts.Measurement(*(getattr(meas, f)[order] for f in artefacts.Measurement.__dataclass_fields__))

    has_body = allp.body >= 0
    real_body = has_body & (allp.kind != KIND_GHOST)
    ids = np.array(boxes.ids + ("",), dtype=object)[np.where(has_body, allp.body, len(boxes))]
    is_vehicle_body = has_body & (allp.body < n_veh)
    body_speed = np.linalg.norm(allp.body_velocity_global_mps[:, :2], axis=1)
    stopped = is_vehicle_body & real_body & (body_speed <= MOVING_SPEED_MPS)
    stopped &= np.array([i not in snapshot.parked_ids for i in ids], dtype=bool)
    rot = global_to_radar.rotation
    pcd = fields.build_fields(meas, allp.kind, all_snr, sidelobe & (allp.kind != KIND_CLUTTER), zone, rot @ s_vel,
                              allp.point_velocity_global_mps @ rot.T, stopped, radar, rng)
    instance = np.where(is_vehicle_body & real_body, ids, "").astype(str)
    body_id = np.where(real_body, ids, "").astype(str)
    return RadarSweep(
        timestamp_us=int(snapshot.timestamp_us), fields=pcd, position_radar_m=pos_radar,
        position_global_m=allp.position_global_m, radial_velocity_mps=v_rel, radial_velocity_comp_mps=v_comp,
        kind=allp.kind.astype(np.uint8), instance_token=instance, body_id=body_id,
        moving=body_speed > MOVING_SPEED_MPS, point_velocity_global_mps=allp.point_velocity_global_mps,
        body_velocity_global_mps=allp.body_velocity_global_mps, body_yaw_rate_radps=allp.body_yaw_rate_radps,
        snr_db=all_snr, scan_index=list_index.astype(np.int8), sensor_position_global_m=s_pos,
        sensor_yaw_global_rad=float(np.arctan2(radar_to_global.rotation[1, 0], radar_to_global.rotation[0, 0])),
        sensor_velocity_global_mps=s_vel,
    )
