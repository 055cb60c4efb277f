"""Ghosts mirrored across guardrails, clutter, noise and quantisation."""
import numpy as np
import pytest
from radar_scenes import boxes, ego, snapshot

from simradar.radar.artefacts import mirror_across_guardrails
from simradar.radar.config import RadarConfig
from simradar.radar.model import simulate_sweep
from simradar.world import KIND_CLUTTER, KIND_GHOST, KIND_VEHICLE
from test_radar_doppler import MOUNT_X_M, QUIET

RAIL_Y_M = 5.0
RAIL = (np.array([[-50.0, RAIL_Y_M, 0.0], [0.0, RAIL_Y_M, 0.0], [300.0, RAIL_Y_M, 0.0]]),)


def test_mirror_function_closed_form():
    p, (v,), ok = mirror_across_guardrails(np.array([[10.0, 2.0, 0.5], [10.0, 8.0, 0.5]]),
                                          (np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0]]),), RAIL, np.zeros(3), 15.0)
    np.testing.assert_allclose(p[0], [10.0, 8.0, 0.5])
    np.testing.assert_allclose(v[0], [1.0, -1.0, 0.0])
    assert ok.tolist() == [True, False]  # the second point is beyond the rail, the sensor on the other side


def test_ghosts_lie_mirrored_across_the_guardrail():
    w, v = 15.0, 20.0
    car = boxes([dict(id="car", center=(40.0, 0.0, 0.75), velocity=(w, 0.0, 0.0))])
    cfg = RadarConfig(**{**QUIET, "ghost_probability": 1.0, "ghost_loss_db": 0.0})
    sw = simulate_sweep(snapshot(ego(v), car, guardrails=RAIL), cfg, np.random.default_rng(0))
    ghost = sw.kind == KIND_GHOST
    # Every near-scan detection of the car has its ghost; the far beam (+-9 deg) misses the images (13 deg left).
    near = sw.scan_index == 0
    assert (ghost & near).sum() == ((sw.kind == KIND_VEHICLE) & near).sum() > 0 and not (ghost & ~near).any()
    g = sw.position_global_m[ghost]
    back = g.copy()
    back[:, 1] = 2 * RAIL_Y_M - g[:, 1]  # mirror back across y = 5
    assert np.all(np.abs(back[:, 0] - 40.0) <= 2.25 + 1e-9) and np.all(np.abs(back[:, 1]) <= 0.9 + 1e-9)
    assert np.all(g[:, 1] > RAIL_Y_M)
    # The mirrored car still moves at w along x: radial velocity from the ghost position, closed form.
    d = g - np.array([MOUNT_X_M, 0.0, 0.5])
    np.testing.assert_allclose(sw.radial_velocity_mps[ghost], (w - v) * d[:, 0] / np.linalg.norm(d, axis=1), atol=1e-9)
    assert set(sw.body_id[ghost]) == {""} and set(sw.instance_token[ghost]) == {""} and sw.moving[ghost].all()


def test_clutter_count_and_place():
    cfg = RadarConfig(**{**QUIET, "clutter_rate_per_sweep": 4.0, "clutter_rcs_mean_dbsm": 60.0})
    rng = np.random.default_rng(0)
    snap = snapshot(ego(10.0))
    sweeps = [simulate_sweep(snap, cfg, rng) for _ in range(200)]
    counts = np.array([len(s) for s in sweeps])
    assert counts.mean() == pytest.approx(4.0, abs=4 * np.sqrt(4.0 / 200))
    kinds = np.concatenate([s.kind for s in sweeps])
    assert set(kinds) == {KIND_CLUTTER}
    p = np.concatenate([s.position_radar_m for s in sweeps])
    r, az = np.hypot(p[:, 0], p[:, 1]), np.degrees(np.abs(np.arctan2(p[:, 1], p[:, 0])))
    assert np.all(((az <= 9) & (r <= 250)) | ((az <= 45) & (r <= 70)) | ((az <= 60) & (r <= 20)))
    assert set(np.concatenate([s.body_id for s in sweeps])) == {""}


def test_quantisation_steps():
    cfg = RadarConfig(clutter_rate_per_sweep=20.0)
    sw = simulate_sweep(snapshot(ego(13.0)), cfg, np.random.default_rng(5))
    f = sw.fields
    assert len(f) > 5
    for name, step in (("x", 0.2), ("y", 0.2), ("vx", 0.25), ("vy", 0.25), ("rcs", 0.5)):
        k = f[name].astype(float) / step
        np.testing.assert_allclose(k, np.round(k), atol=1e-4, err_msg=name)
