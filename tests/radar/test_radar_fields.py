"""nuScenes field layout, dyn_prop logic and the quality flags the devkit's default filters act on."""
import numpy as np
from radar_scenes import boxes, ego, highway_scene, snapshot

from simradar.radar.config import RadarConfig
from simradar.radar import fields
from simradar.radar.fields import RADAR_DTYPE, rms_code
from simradar.radar.model import simulate_sweep
from simradar.world import KIND_CLUTTER, KIND_GHOST, KIND_SCENERY, KIND_UNDERBODY, KIND_VEHICLE
from test_radar_doppler import QUIET

NUSCENES_LAYOUT = [("x", "f4"), ("y", "f4"), ("z", "f4"), ("dyn_prop", "i1"), ("id", "i2"), ("rcs", "f4"),
                   ("vx", "f4"), ("vy", "f4"), ("vx_comp", "f4"), ("vy_comp", "f4"), ("is_quality_valid", "i1"),
                   ("ambig_state", "i1"), ("x_rms", "i1"), ("y_rms", "i1"), ("invalid_state", "i1"), ("pdh0", "i1"),
                   ("vx_rms", "i1"), ("vy_rms", "i1")]


def test_dtype_matches_the_pcd_layout():
    assert [(n, RADAR_DTYPE[n].str[1:]) for n in RADAR_DTYPE.names] == NUSCENES_LAYOUT
    assert RADAR_DTYPE.itemsize == 43  # the pcd record '<fffbhfffffbbbbbbbb'


def test_rms_code_ends():
    np.testing.assert_array_equal(rms_code(np.array([0.0, 0.005, 10.0, 1e3])), [0, 0, 30, 30])
    assert rms_code(np.array([0.1]))[0] == 12  # 0.005 * (2000 ** (1/30)) ** 12 = 0.105


def _sweeps(n=15, **radar):
    cfg = RadarConfig(**radar)
    out = []
    for seed in range(n):
        rng = np.random.default_rng(seed)
        out.append(simulate_sweep(highway_scene(rng), cfg, rng))
    return out


def test_dyn_prop_static_and_moving():
    sweeps = _sweeps()
    dyn = np.concatenate([s.fields["dyn_prop"] for s in sweeps])
    kind = np.concatenate([s.kind for s in sweeps])
    moving = np.concatenate([s.moving for s in sweeps])
    static = kind == KIND_SCENERY
    assert np.isin(dyn[static], [1, 3]).mean() > 0.9
    veh_moving = np.isin(kind, [KIND_VEHICLE, KIND_UNDERBODY]) & moving
    assert np.isin(dyn[veh_moving], [0, 2]).mean() > 0.85
    assert np.all(np.concatenate([s.fields["z"] for s in sweeps]) == 0)


def test_oncoming_and_stopped_and_parked():
    cars = boxes([dict(id="oncoming", center=(50.0, 6.0, 0.75), velocity=(-20.0, 0.0, 0.0), yaw=np.pi),
                  dict(id="stopped", center=(30.0, -4.0, 0.75)),
                  dict(id="parked", center=(30.0, 4.0, 0.75))])
    cfg = RadarConfig(**{**QUIET, "dyn_prop_error_rate": 0.0, "stopped_label_probability": 0.5})
    rng = np.random.default_rng(0)
    sweeps = [simulate_sweep(snapshot(ego(15.0), cars, parked=frozenset({"parked"})), cfg, rng) for _ in range(20)]
    get = lambda name: np.concatenate([s.fields["dyn_prop"][s.body_id == name] for s in sweeps])  # noqa: E731
    assert set(get("oncoming")) == {2}
    stopped = get("stopped")
    assert set(stopped) <= {1, 3, 7} and 0.3 < np.mean(stopped == 7) < 0.7
    assert set(get("parked")) <= {1, 3}


def test_crossing_vehicle():
    car = boxes([dict(id="x", center=(40.0, 0.0, 0.75), velocity=(0.0, 10.0, 0.0), yaw=np.pi / 2)])
    cfg = RadarConfig(**{**QUIET, "dyn_prop_error_rate": 0.0})
    sw = simulate_sweep(snapshot(ego(0.0), car), cfg, np.random.default_rng(0))
    assert len(sw) > 0 and set(sw.fields["dyn_prop"]) <= {5, 6}


def test_default_devkit_filters_drop_mostly_what_is_not_a_clean_return():
    """Dropped by the devkit defaults: artefacts, weak returns and returns crowded by an unresolved stronger
    neighbour; kept: isolated strong returns in the far beam. Crowding is recomputed here from the pcd alone."""
    sweeps = _sweeps(30, clutter_rate_per_sweep=20.0)
    f = np.concatenate([s.fields for s in sweeps])
    kind = np.concatenate([s.kind for s in sweeps])
    kept = (f["invalid_state"] == 0) & (f["ambig_state"] == 3) & (f["dyn_prop"] <= 6)
    artefact = np.isin(kind, [KIND_CLUTTER, KIND_GHOST])
    far_in_near = [(s.scan_index == 0) & (np.hypot(s.fields["x"], s.fields["y"]) > 95.0) for s in sweeps]  # 0x0f
    isolated_strong = np.concatenate([_isolated(s.fields, s.scan_index) & (s.fields["rcs"] >= 3.0) & (s.snr_db > 25.0)
                                      & (np.abs(np.degrees(np.arctan2(s.fields["y"], s.fields["x"]))) < 8.0) & ~late
                                      for s, late in zip(sweeps, far_in_near)])
    assert np.all(np.concatenate([s.fields["invalid_state"][late & (s.fields["invalid_state"] < 0x09)]
                                  for s, late in zip(sweeps, far_in_near)]) == 0x0F)
    clean = isolated_strong & ~artefact
    assert clean.sum() > 30 and artefact.sum() > 30
    assert kept[clean].mean() > 0.85  # clean returns survive
    assert (~kept[artefact]).mean() > (~kept[clean]).mean() + 0.3  # artefacts are dropped far more often
    assert set(f["is_quality_valid"]) == {1}


def _isolated(f: np.ndarray, scan_index: np.ndarray) -> np.ndarray:
    """(N,) no other cluster of the same scan's list within 4 m and 4 deg (far list) or 8 deg (near list): wider than
    the 1.6 resolution cells within which the sensor flags neighbours (far 2.9 m, 2.6 deg; near 0.6 m, 7.2 deg)."""
    r, az = np.hypot(f["x"], f["y"]), np.arctan2(f["y"], f["x"])
    window = np.radians(np.where(scan_index == 0, 8.0, 4.0))
    close = (np.abs(r[:, None] - r[None]) < 4.0) & (np.abs(az[:, None] - az[None]) < window[:, None])
    close &= scan_index[:, None] == scan_index[None, :]
    return close.sum(axis=1) == 1


def test_invalid_state_rules_closed_form():
    """Two clusters in one far-scan cell (0.5 m, 0.5 deg apart): the weaker is 0x0b (3 dB weaker) or 0x09 (15 dB),
    the stronger 0x10; a lone weak one 0x04; a side-lobe one 0x07 with code 0 rms fields and dyn_prop 4."""
    cfg = RadarConfig(**{**QUIET, "interference_cells": 1.0})
    r = np.array([100.0, 100.5, 100.0, 100.5, 150.0, 60.0])
    az = np.radians([0.0, 0.5, 5.0, 5.5, -3.0, 8.0])
    snr = np.array([20.0, 17.0, 30.0, 15.0, 20.0, 20.0])
    rcs = np.array([5.0, 5.0, 5.0, 5.0, -3.0, 5.0])
    side = np.array([False] * 5 + [True])
    zone = np.zeros(6, int)
    nb = fields.unresolved_neighbours(r, az, np.full(6, 1.79), np.full(6, np.radians(1.6)))
    state = fields.invalid_states(snr, rcs, nb, side, np.zeros(6, bool), cfg)
    np.testing.assert_array_equal(state, [0x10, 0x0B, 0x10, 0x09, 0x04, 0x07])
    from simradar.radar.artefacts import Measurement
    meas = Measurement(r * np.cos(az), r * np.sin(az), np.zeros(6), rcs)
    out = fields.build_fields(meas, np.zeros(6, np.uint8), snr, side, zone, np.zeros(3), np.zeros((6, 3)),
                              np.zeros(6, bool), cfg, np.random.default_rng(0))
    assert out["dyn_prop"][5] == 4 and out["x_rms"][5] == out["vx_rms"][5] == out["ambig_state"][5] == 0
    assert out["pdh0"].tolist() == [1, 3, 1, 3, 3, 6]


def test_rms_codes_grow_as_the_snr_falls():
    """At boresight sigma_x = sqrt(floor^2 + (scale x cell)^2 / SNR), the SNR not below the Swerling I threshold
    (Pd = 0.5 at Pfa 1e-6: 12.8 dB): x_rms is the code of that sigma; 10 dB and 0 dB give the threshold's code."""
    cfg = RadarConfig(**QUIET)
    snr_db = np.array([40.0, 20.0, 10.0, 0.0])
    n = len(snr_db)
    from simradar.radar.artefacts import Measurement
    meas = Measurement(np.full(n, 100.0), np.zeros(n), np.zeros(n), np.full(n, 10.0))
    out = fields.build_fields(meas, np.zeros(n, np.uint8), snr_db, np.zeros(n, bool), np.zeros(n, int), np.zeros(3),
                              np.zeros((n, 3)), np.zeros(n, bool), cfg, np.random.default_rng(0))
    snr = np.maximum(10 ** (snr_db / 10), np.log(cfg.false_alarm_probability) / np.log(0.5) - 1)  # CFAR threshold
    sigma = np.sqrt(cfg.position_rms_floor_m**2 + (cfg.range_rms_snr_scale * 1.79) ** 2 / snr)
    expected = np.round(np.log(sigma / 0.005) / (np.log(2000.0) / 30)).astype(int)
    np.testing.assert_array_equal(out["x_rms"], expected)
    assert np.all(np.diff(out["x_rms"]) >= 0) and out["x_rms"][-1] > out["x_rms"][0]
    assert out["x_rms"][2] == out["x_rms"][3]
    assert set(out["vy_rms"]) == {cfg.lateral_velocity_rms_code}


def test_near_scan_clusters_beyond_95_m_in_the_far_beam_are_flagged_0x0f():
    """Posts at 110 m: on boresight the near scan flags its cluster 0x0f (valid, above 95 m in near range) and the
    far scan reports it valid; at 20 deg only the near scan sees it, unflagged (0x0f stands inside the far beam)."""
    from simradar.radar.config import FovZone

    zones = (FovZone(half_angle_deg=9.0, max_range_m=250.0, scan="far"),
             FovZone(half_angle_deg=45.0, max_range_m=128.0, gain_db=-10.0, range_resolution_m=0.39,
                     azimuth_resolution_deg=4.5, scan="near"))
    cfg = RadarConfig(**{**QUIET, "fov_zones": zones, "dyn_prop_error_rate": 0.0})
    posts = boxes([dict(id=f"scenery/post/{i}", category="static.post", size=(0.1, 0.1, 1.0), rcs=20.0,
                        center=(3.412 + 110.0 * np.cos(b), 110.0 * np.sin(b), 0.5))
                   for i, b in enumerate(np.radians([0.0, 20.0]))])
    sw = simulate_sweep(snapshot(ego(10.0), scenery=posts), cfg, np.random.default_rng(0))
    state = {(int(k), b): int(s) for k, b, s in zip(sw.scan_index, sw.body_id, sw.fields["invalid_state"])}
    assert state == {(0, "scenery/post/0"): fields.FAR_IN_NEAR, (0, "scenery/post/1"): fields.VALID,
                     (1, "scenery/post/0"): fields.VALID}
    assert set(sw.fields["pdh0"]) == {1}
