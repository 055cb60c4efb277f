"""Scenery is culled to the field of view before scatterers are placed: no box that could give a point inside a zone
is dropped (checked against scatterers of every box), and boxes clearly outside every zone are."""
import numpy as np
from radar_scenes import boxes, ego, highway_scene, snapshot

from simradar.radar import detection, scatterers
from simradar.radar.config import RadarConfig
from simradar.radar.model import _within_zones, simulate_sweep

RADAR = RadarConfig()


def _all_scatterers_in_fov(scene, radar: RadarConfig, seed: int) -> np.ndarray:
    """Box indices of scenery scatterers inside the field of view, placing points on every box (no cull)."""
    to_global = scene.ego.pose.compose(radar.extrinsic)
    pts = scatterers.box_scatterers(
        scene.scenery, to_global.translation_m, radar.scenery_point_spacing_m, np.radians(radar.azimuth_cell_deg),
        radar.max_points_per_scenery, radar.scatterer_rcs_spread_db, radar.face_aspect_exponent,
        radar.corner_gain_db, radar.scatterer_height_fraction, np.random.default_rng(seed))
    r, az = detection.range_azimuth(to_global.inverse().apply(pts.position_global_m))
    return pts.box_index[np.isfinite(detection.beam_gain_db(r, az, radar))]


def test_cull_keeps_every_box_with_a_scatterer_in_the_field_of_view():
    for seed in range(4):
        scene = highway_scene(np.random.default_rng(seed))
        keep = _within_zones(scene.scenery, scene.ego.pose.compose(RADAR.extrinsic).inverse(), RADAR)
        seen = _all_scatterers_in_fov(scene, RADAR, seed)
        assert len(seen) > 20
        assert keep[seen].all()
        assert not keep.all()  # and it does drop something on a highway


def test_cull_by_zone_range_and_angle_closed_form():
    """Posts (0.12 m) around a radar at the origin (mount at x = 3.412 m): the far zone +-9 deg to 250 m, the near
    zones +-45 deg to 70 m and +-60 deg to 20 m."""
    mount_x = RADAR.translation_ego_m[0]
    spots = {  # radar-frame (range, azimuth deg) -> kept?
        (100.0, 5.0): True, (245.0, 0.0): True, (260.0, 0.0): False, (100.0, 20.0): False, (60.0, 40.0): True,
        (75.0, 40.0): False, (15.0, 55.0): True, (30.0, 55.0): False, (10.0, 120.0): False, (5.0, 180.0): False,
    }
    rows = []
    for j, (r, az) in enumerate(spots):
        a = np.radians(az + RADAR.yaw_deg)
        rows.append(dict(id=f"scenery/post/{j:04d}", category="static.post",
                         center=(mount_x + r * np.cos(a), r * np.sin(a), 0.4), size=(0.12, 0.12, 0.8)))
    scene = snapshot(ego(), scenery=boxes(rows))
    keep = _within_zones(scene.scenery, scene.ego.pose.compose(RADAR.extrinsic).inverse(), RADAR)
    assert keep.tolist() == list(spots.values())


def test_culled_sweep_still_sees_the_scenery_in_view():
    scene = highway_scene(np.random.default_rng(7))
    sweep = simulate_sweep(scene, RADAR, np.random.default_rng(7))
    ids = {b for b, k in zip(sweep.body_id, sweep.kind) if k == 1}
    assert len(ids) > 5 and all(i.startswith("scenery/") for i in ids)
