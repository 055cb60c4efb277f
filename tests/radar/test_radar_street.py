"""Physical false-alarm rate (Pfa x resolution cells) and the city's street furniture as visible scenery returns."""
from pathlib import Path

import numpy as np
import pytest
from radar_scenes import ego, snapshot

from simradar.config import load_sim_config
from simradar.radar import artefacts
from simradar.radar.config import RadarConfig
from simradar.radar.model import simulate_sweep
from simradar.world import KIND_CLUTTER, KIND_SCENERY, KIND_UNDERBODY
from test_radar_doppler import QUIET

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
FURNITURE = ("kerb", "tree", "bin", "hydrant", "bollard", "railing")  # scenery/<kind>/NNNN ids of traffic/city.py


def test_false_alarm_rate_is_pfa_times_the_rigs_range_azimuth_cells():
    radar = load_sim_config(CONFIGS / "sim" / "urban.yaml").rig.radar
    # ARS 408-21 zones of the rig: (range gate / range cell) x (full width / azimuth cell), by hand; far scan one zone,
    # near scan two (its +-45 deg and +-60 deg patterns, one 128 m gate).
    far = 250.0 / 1.79 * 18.0 / 1.6
    near = 128.0 / 0.39 * 90.0 / 4.5 + 128.0 / 0.39 * 120.0 / 12.3
    assert far + near == pytest.approx(11337.4, abs=0.1)
    assert artefacts.false_alarm_rate_per_sweep(radar) == pytest.approx(1e-6 * (far + near), rel=1e-9)
    assert artefacts.false_alarm_rate_per_sweep(radar, "far") == pytest.approx(1e-6 * far, rel=1e-9)
    assert artefacts.false_alarm_rate_per_sweep(radar, "near") == pytest.approx(1e-6 * near, rel=1e-9)
    fixed = radar.model_copy(update={"clutter_rate_per_sweep": 7.0})
    assert artefacts.false_alarm_rate_per_sweep(fixed) == 7.0
    assert artefacts.false_alarm_rate_per_sweep(fixed, "far") + artefacts.false_alarm_rate_per_sweep(fixed, "near") \
        == pytest.approx(7.0, rel=1e-12)


def test_false_alarms_sit_just_above_the_threshold():
    pfa = 1e-3  # 5.66 false alarms per sweep over the same cells
    cfg = RadarConfig(**{**QUIET, "clutter_rate_per_sweep": None, "clutter_rcs_mean_dbsm": None,
                         "false_alarm_probability": pfa})
    rng = np.random.default_rng(1)
    sweeps = [simulate_sweep(snapshot(ego(10.0)), cfg, rng) for _ in range(300)]
    counts = np.array([len(s) for s in sweeps])
    rate = pfa * 5661.3
    assert counts.mean() == pytest.approx(rate, abs=4 * np.sqrt(rate / 300))
    kind = np.concatenate([s.kind for s in sweeps])
    assert set(kind) == {KIND_CLUTTER}
    # Noise power (mean 1) above the threshold T = -ln(Pfa) is T + Exp(1); the apparent SNR is that power - 1.
    snr = 10.0 ** (np.concatenate([s.snr_db for s in sweeps]) / 10.0)
    threshold = -np.log(pfa)
    assert snr.min() >= threshold - 1.0 - 1e-9
    assert snr.mean() == pytest.approx(threshold, abs=4 / np.sqrt(len(snr)))


@pytest.fixture(scope="module")
def urban_sweeps():
    from simradar.camera.render import render_frame
    from simradar.export.visibility import radar_points_visible
    from simradar.generate import scene_traffic

    cfg = load_sim_config(CONFIGS / "sim" / "urban.yaml", ["scene_seconds=6.0"])
    traffic = scene_traffic(cfg, 0)
    rng = np.random.default_rng(0)
    out = []
    for t_us in range(0, 6_000_000, 1_000_000):
        snap = traffic.snapshot(cfg.export.start_timestamp_us + t_us)  # scene 0 starts there
        sweep = simulate_sweep(snap, cfg.rig.radar, rng)
        index = {b: i + 1 for i, b in enumerate(snap.all_boxes.ids)}
        depth = render_frame(snap, cfg.rig.camera, np.random.default_rng(0), index).depth_m
        visible = radar_points_visible(sweep.position_radar_m, sweep.kind, np.asarray(sweep.body_id, str), snap.ego,
                                       snap.vehicles, snap.ego, snap.vehicles, cfg.rig.radar, cfg.rig.camera, depth,
                                       cfg.export.visibility_tolerance_m, cfg.export.visibility_tolerance_rel)
        out.append((sweep, visible))
    return out


def test_street_furniture_gives_visible_scenery_returns(urban_sweeps):
    furniture = visible_furniture = 0
    for sweep, visible in urban_sweeps:
        kind_of = np.array([b.split("/")[1] if b.startswith("scenery/") else "" for b in sweep.body_id])
        on = np.isin(kind_of, FURNITURE)
        assert np.all((sweep.kind[on] == KIND_SCENERY) | (sweep.kind[on] == KIND_UNDERBODY))  # seen, or under a car
        assert np.all(sweep.instance_token[on] == "")
        furniture += on.sum()
        visible_furniture += (on & visible).sum()
        assert not np.any(visible[sweep.kind == KIND_CLUTTER])
    assert furniture >= 3 and visible_furniture >= 1
