"""Field of view, radar equation, Swerling I probability and the detection cap, against closed forms."""
from pathlib import Path

import numpy as np
import pytest
from radar_scenes import boxes, ego, snapshot

from simradar.radar.config import RadarConfig
from simradar.radar.detection import detection_probability
from simradar.radar.model import simulate_sweep
from test_radar_doppler import MOUNT_X_M, QUIET


def _post(i, range_m, bearing_deg, rcs=40.0):
    b = np.radians(bearing_deg)
    return dict(id=f"scenery/post/{i}", category="static.post", size=(0.01, 0.01, 1.0), rcs=rcs,
                center=(MOUNT_X_M + range_m * np.cos(b), range_m * np.sin(b), 0.5))


@pytest.mark.parametrize(
    "range_m, bearing_deg, inside",
    [(30, 30, True), (100, 30, False), (100, 5, True), (240, 7, True), (240, 12, False), (260, 0, False),
     (15, 55, True), (30, 55, False), (15, 65, False), (60, -40, True), (75, -40, False)],
)
def test_field_of_view_zones(range_m, bearing_deg, inside):
    snap = snapshot(ego(10.0), scenery=boxes([_post(0, range_m, bearing_deg)]))
    sw = simulate_sweep(snap, RadarConfig(**QUIET), np.random.default_rng(0))
    assert (len(sw) == 1) is inside


def test_swerling_closed_form():
    pfa = 1e-6
    assert detection_probability(np.array([0.0]), pfa)[0] == pytest.approx(np.sqrt(pfa))  # SNR 1 -> Pfa^(1/2)
    assert detection_probability(np.array([-np.inf]), pfa)[0] == pytest.approx(pfa)
    p = detection_probability(np.array([0.0, 10.0, 20.0, 30.0]), pfa)
    assert np.all(np.diff(p) > 0) and p[-1] > 0.98


def test_detection_rate_falls_with_range_as_radar_equation_says():
    cfg = RadarConfig(**{**QUIET, "reference_snr_db": 5.0, "corner_gain_db": 0.0})
    ranges = np.array([90.0, 140.0, 190.0, 240.0])
    posts = boxes([_post(i, r, 0.0, rcs=15.0) for i, r in enumerate(ranges)])
    snap = snapshot(ego(10.0), scenery=posts)
    n = 400
    hits = np.zeros(len(ranges))
    rng = np.random.default_rng(7)
    for _ in range(n):
        sw = simulate_sweep(snap, cfg, rng)
        for i in range(len(ranges)):
            hits[i] += f"scenery/post/{i}" in set(sw.body_id)
    snr = 5.0 + 15.0 - 40 * np.log10(ranges / 100.0)  # zone gain 0 and no edge loss on boresight
    expected = (1e-6) ** (1.0 / (1.0 + 10 ** (snr / 10)))
    rate = hits / n
    assert np.all(np.diff(rate) < 0)
    tolerance = 4 * np.sqrt(expected * (1 - expected) / n) + 0.01  # 4 sigma of a binomial rate
    assert np.all(np.abs(rate - expected) <= tolerance), (rate, expected)


def test_max_detections_keeps_the_strongest():
    rows = [_post(i, 20.0 + i, (i % 9) - 4.0, rcs=float(i)) for i in range(30)]
    cfg = RadarConfig(**{**QUIET, "max_detections": 10, "corner_gain_db": 0.0})
    sw = simulate_sweep(snapshot(ego(5.0), scenery=boxes(rows)), cfg, np.random.default_rng(0))
    assert len(sw) == 10
    # SNR = ref + rcs_i - 40 log10(R_i): rcs grows 1 dB per post, the range loss < 1 dB: the last 10 are strongest.
    assert set(sw.body_id) == {f"scenery/post/{i}" for i in range(20, 30)}
    np.testing.assert_array_equal(sw.fields["id"], np.arange(10))


def test_ground_multipath_two_ray_closed_form():
    """Path difference 2 h_s h_p / R: a quarter-wavelength difference (phase pi/2) gives |1 - j rho|^4; half a
    wavelength (phase pi) the constructive maximum (1 + rho)^4; rho = 0 no effect."""
    from simradar.radar import detection

    cfg = RadarConfig(ground_reflection_coefficient=0.4, wavelength_m=0.004)
    h_s, r = 0.5, 50.0
    h_p = np.array([0.25, 0.5]) * 0.004 * r / (2 * h_s)  # dL = lambda / 4, lambda / 2
    got = detection.ground_multipath_db(np.full(2, r), h_s, h_p, cfg)
    np.testing.assert_allclose(got, [40 * np.log10(np.hypot(1.0, 0.4)), 40 * np.log10(1.4)], atol=1e-9)
    quiet = RadarConfig(ground_reflection_coefficient=0.0)
    np.testing.assert_array_equal(detection.ground_multipath_db(np.full(2, r), h_s, h_p, quiet), [0.0, 0.0])


def test_side_lobes_just_outside_the_zone_edges():
    from simradar.radar import detection

    cfg = RadarConfig(sidelobe_margin_deg=3.0, sidelobe_loss_db=15.0)
    r = np.array([100.0, 100.0, 100.0, 50.0, 50.0])
    az = np.radians([5.0, 10.5, 13.0, 47.0, 49.0])  # far main; far side lobe; outside; near side lobe; outside
    gain, side, zone = detection.beam(r, az, cfg)
    np.testing.assert_array_equal(side, [False, True, False, True, False])
    np.testing.assert_array_equal(zone, [0, 0, -1, 1, -1])
    assert gain[1] == -cfg.beam_edge_loss_db - 15.0 and np.isneginf(gain[[2, 4]]).all()


def test_elevation_beam_limits_each_zone():
    from simradar.radar import detection
    from simradar.radar.config import FovZone

    far = FovZone(half_angle_deg=9.0, max_range_m=250.0, elevation_half_angle_deg=7.0)
    near = FovZone(half_angle_deg=45.0, max_range_m=70.0, gain_db=-15.0, elevation_half_angle_deg=10.0)
    cfg = RadarConfig(fov_zones=(far, near), sidelobe_margin_deg=0.0)
    # radar-frame points: (x, y, z); elevation = atan(z / horizontal range)
    pts = np.array([[50.0, 0.0, 50.0 * np.tan(np.radians(6.0))],    # inside the far beam
                    [50.0, 0.0, 50.0 * np.tan(np.radians(8.0))],    # above the far beam, inside the near one
                    [50.0, 0.0, 50.0 * np.tan(np.radians(11.0))],   # above both
                    [100.0, 0.0, 100.0 * np.tan(np.radians(8.0))]])  # above the far beam, beyond the near range
    el = detection.elevation_rad(pts)
    np.testing.assert_allclose(np.degrees(el), [6.0, 8.0, 11.0, 8.0], atol=1e-9)
    r, az = detection.range_azimuth(pts)
    gain, side, zone = detection.beam(r, az, cfg, el)
    np.testing.assert_array_equal(zone, [0, 1, -1, -1])
    assert gain[0] == 0.0 and gain[1] == -15.0 and np.isneginf(gain[2:]).all()
    np.testing.assert_array_equal(np.isfinite(detection.beam_gain_db(r, az, cfg, el)), [True, True, False, False])
    np.testing.assert_array_equal(detection.beam(r, az, cfg)[2], [0, 0, 0, 0])  # no elevation given: in plane


def test_one_cluster_per_range_azimuth_doppler_cell():
    from simradar.radar import detection

    cell_r, cell_az = np.full(5, 1.79), np.full(5, np.radians(1.6))
    r = np.array([100.0, 100.5, 100.5, 103.0, 100.2])
    az = np.radians([0.0, 0.5, 0.5, 0.0, 0.3])
    v = np.array([-10.0, -10.05, -10.05, -10.0, 3.0])  # the last: same cell, other Doppler (a moving target)
    snr = np.array([20.0, 25.0, 25.0, 10.0, 5.0])
    keep = detection.resolved_peaks(r, az, v, snr, cell_r, cell_az, 0.1)
    # 1 and 2 tie (the lower index wins) and absorb 0; 3 is two range cells away; 4 is resolved in Doppler
    np.testing.assert_array_equal(keep, [False, True, False, True, True])
    assert detection.resolved_peaks(r[:1], az[:1], v[:1], snr[:1], cell_r[:1], cell_az[:1], 0.1).all()


def test_rig_zone_gains_follow_the_data_sheet_ranges():
    """nuScenes rig: a 10 dBsm car is detected with Pd 0.5 out to 250 m on the far boresight, 100 m on the near
    boresight and 20 m at the +-60 deg edge of the wide zone (ARS 408-21 data sheet), by the 1/R^4 radar equation."""
    from simradar.config import load_rig_config
    from simradar.radar import detection

    radar = load_rig_config(Path(__file__).resolve().parents[2] / "configs/rig/nuscenes.yaml").radar
    threshold_db = 10 * np.log10(np.log(radar.false_alarm_probability) / np.log(0.5) - 1.0)  # Swerling I, Pd 0.5
    r = np.array([100.0, 50.0, 15.0])  # inside each zone's range gate
    az_deg = np.array([0.0, 30.0, 60.0])  # far boresight; near zone outside the far beam; wide zone edge
    snr = detection.snr_db(np.full(3, 10.0), r, detection.beam_gain_db(r, np.radians(az_deg), radar), radar)
    boresight_back = np.array([0.0, radar.beam_edge_loss_db * (30.0 / 45.0) ** 2, 0.0])  # the wide range is at its edge
    reach_m = r * 10 ** ((snr + boresight_back - threshold_db) / 40.0)
    np.testing.assert_allclose(reach_m, [250.0, 100.0, 20.0], rtol=0.01)


def test_cap_fills_the_near_list_first_then_the_far_list():
    from simradar.radar import detection

    lists = np.array([1, 0, 0, 1, 0, 1, 1])  # 0: near, 1: far (scan_order)
    snr = np.array([30.0, 5.0, 20.0, 10.0, 15.0, 40.0, 20.0])
    np.testing.assert_array_equal(detection.capped_lists(lists, snr, 5), [0, 1, 2, 4, 5])  # 3 near + 2 strongest far
    np.testing.assert_array_equal(detection.capped_lists(lists, snr, 2), [2, 4])  # the near list alone fills the cap
    np.testing.assert_array_equal(detection.capped_lists(lists, snr, 10), np.arange(7))
