"""The compiled line of sight (simradar.radar.fast) against visibility.py's numpy path, the reference."""
import numpy as np
import pytest
from radar_scenes import highway_scene

from simradar.radar import fast
from simradar.radar.visibility import hidden_by_vehicles

pytestmark = pytest.mark.skipif(not fast.AVAILABLE, reason="numba not installed")


def _street(rng: np.random.Generator, n_vehicles: int):
    """A crowded street: cars and trucks at random yaws around the sensor (at the origin), some overlapping."""
    from radar_scenes import boxes

    rows = []
    while len(rows) < n_vehicles:
        truck = rng.random() < 0.25
        length, width, height = (12.0, 2.5, 3.6) if truck else (4.5, 1.8, 1.5)
        centre = rng.uniform([-30, -30], [60, 30])
        if np.hypot(*centre) > 0.5 * length + 2.0:  # none around the sensor at the origin
            rows.append(dict(id=f"v{len(rows)}", center=(*centre, height / 2), size=(width, length, height),
                             yaw=rng.uniform(-np.pi, np.pi)))
    return boxes(rows)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("clearance_m", [0.0, 0.25])
def test_compiled_line_of_sight_matches_numpy(seed, clearance_m):
    rng = np.random.default_rng(seed)
    vehicles = _street(rng, 25)
    n = 4000
    corners = vehicles.corners_global_m
    # Points on the vehicles' footprint edges and corners (their own vehicle or not), on the ground and up in the air.
    on = rng.integers(0, len(vehicles), n // 2)
    k = rng.integers(0, 4, n // 2)
    f = rng.choice([0.0, 0.3, 1.0], n // 2)[:, None]
    edge = corners[on, 4 + k] + f * (corners[on, 4 + (k + 1) % 4] - corners[on, 4 + k])
    edge[:, 2] = rng.uniform(0.0, 3.0, n // 2)
    free = np.column_stack([rng.uniform(-60, 120, n // 2), rng.uniform(-60, 60, n // 2), rng.uniform(0, 6, n // 2)])
    points = np.concatenate([edge, free])
    own = np.r_[np.where(rng.random(n // 2) < 0.7, on, -1), np.full(n // 2, -1)]
    sensor = np.array([0.0, 0.0, 0.5])
    compiled = hidden_by_vehicles(points, own, sensor, vehicles, clearance_m, use_numba=True)
    reference = hidden_by_vehicles(points, own, sensor, vehicles, clearance_m, use_numba=False)
    np.testing.assert_array_equal(compiled, reference)
    assert 0.05 < reference.mean() < 0.95  # both answers are common


def test_compiled_line_of_sight_matches_numpy_on_a_highway():
    snap = highway_scene(np.random.default_rng(2))
    scenery = snap.scenery.center_global_m
    points = np.concatenate([snap.vehicles.corners_global_m.reshape(-1, 3), scenery])
    own = np.r_[np.repeat(np.arange(len(snap.vehicles)), 8), np.full(len(scenery), -1)]
    sensor = np.array([1.0, 0.0, 0.5])
    a = hidden_by_vehicles(points, own, sensor, snap.vehicles, 0.25, use_numba=True)
    b = hidden_by_vehicles(points, own, sensor, snap.vehicles, 0.25, use_numba=False)
    np.testing.assert_array_equal(a, b)
    assert b.any() and not b.all()


@pytest.mark.parametrize("seed", range(3))
def test_compiled_resolved_peaks_match_numpy(seed):
    """Detections crowded into a few cells, with equal SNRs (ties go to the lower index) and two cell sizes."""
    from simradar.radar.detection import resolved_peaks

    rng = np.random.default_rng(seed)
    n = 400
    r = rng.choice(np.linspace(5.0, 60.0, 40), n) + rng.uniform(0, 0.5, n)
    az = rng.uniform(-0.3, 0.3, n)
    v = rng.choice([-3.0, 0.0, 0.1, 12.0], n)
    snr = rng.choice(np.arange(10.0, 30.0, 2.5), n)
    wide = rng.random(n) < 0.5
    cell_r, cell_az = np.where(wide, 0.39, 1.79), np.where(wide, np.radians(3.2), np.radians(0.6))
    a = resolved_peaks(r, az, v, snr, cell_r, cell_az, 0.37, use_numba=True)
    b = resolved_peaks(r, az, v, snr, cell_r, cell_az, 0.37, use_numba=False)
    np.testing.assert_array_equal(a, b)
    assert 0.05 < b.mean() < 0.95


def test_compiled_ranks_within_groups_match_the_lexsort():
    """Scatterers' ranks within their boxes: groups in any order, empty groups, equal keys (ranked by position)."""
    from simradar.radar.scatterers import _rank_within_groups

    rng = np.random.default_rng(5)
    group = rng.integers(0, 60, 3000)  # some of the 80 groups stay empty
    key = np.round(rng.normal(0.0, 1.0, 3000), 1)  # many equal keys
    key[rng.random(3000) < 0.2] -= 1e6  # corners come first in their box
    compiled = _rank_within_groups(group, key, 80, use_numba=True)
    reference = _rank_within_groups(group, key, 80, use_numba=False)
    np.testing.assert_array_equal(compiled, reference)
    assert reference.max() > 30
