"""nuScenes field layout, dyn_prop logic and the quality flags the devkit's default filters act on."""
import numpy as np
from radar_scenes import boxes, ego, highway_scene, snapshot

from simradar.radar.config import RadarConfig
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


def _sweeps(n=15):
    cfg = RadarConfig()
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


def test_default_devkit_filters_drop_mostly_artefacts():
    sweeps = _sweeps()
    f = np.concatenate([s.fields for s in sweeps])
    kind = np.concatenate([s.kind for s in sweeps])
    kept = (f["invalid_state"] == 0) & (f["ambig_state"] == 3) & (f["dyn_prop"] <= 6)
    artefact = np.isin(kind, [KIND_CLUTTER, KIND_GHOST])
    assert (~kept[artefact]).mean() > 0.6
    assert (~kept[~artefact]).mean() < 0.15
    assert np.isin(kind[~kept], [KIND_CLUTTER, KIND_GHOST]).any() and (f["dyn_prop"][~kept] == 7).any()
    assert set(f["is_quality_valid"]) == {1}
