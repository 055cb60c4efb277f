"""How many radar scatterers hidden by a vehicle have a clear specular ground-bounce path, and what the bounce path
under the blockers costs, against the rig's fixed under-body model (`underbody_probability` of the hidden points
return, `underbody_loss_db` weaker).

The path loss is `simradar.radar.visibility.underbody_path_loss_db` (the model's `underbody_path: ground_bounce`):
one road bounce each way where the line from the mirrored sensor to the point avoids every body and its mirror
image below the road (a clear path: 40 log10(1 / rho_road)), plus the guided bounces under each blocker it meets.

    .venv/bin/python scripts/underbody_geometry.py [--config configs/sim/urban.yaml] [--scenes 2] [--seconds 12]

Prints, per ego-speed bin, the radar sweeps' mean candidate points in the field of view, the share hidden by a
vehicle, the share of the hidden ones whose bounce path is clear, and the median path loss of the hidden ones.
"""
from __future__ import annotations

import argparse

import numpy as np

from simradar.config import load_sim_config
from simradar.generate import scene_plan, scene_traffic
from simradar.radar import detection, visibility
from simradar.radar.model import _surface_points
from simradar.world import KIND_VEHICLE

SPEED_BINS_MPS = ((0.0, 0.3), (0.3, 5.0), (5.0, 99.0))


def sweep_counts(snapshot, radar, rng) -> tuple[int, int, int, np.ndarray]:
    """(candidates in the field of view, hidden by a vehicle, hidden with a clear ground-bounce path, (K,) the
    two-way path loss in dB of each of the K hidden ones)."""
    radar_to_global = snapshot.ego.pose.compose(radar.extrinsic)
    global_to_radar = radar_to_global.inverse()
    sensor = radar_to_global.translation_m
    pts = _surface_points(snapshot, radar, sensor, global_to_radar, rng)
    p = global_to_radar.apply(pts.position_global_m)
    r, az = detection.range_azimuth(p)
    pts = pts.take(np.isfinite(detection.beam(r, az, radar, detection.elevation_rad(p))[0]))
    own = np.where(pts.kind == KIND_VEHICLE, pts.body, -1)
    clearance, rho = radar.vehicle_ground_clearance_m, radar.ground_reflection_coefficient
    hidden = visibility.hidden_by_vehicles(pts.position_global_m, own, sensor, snapshot.vehicles, clearance)
    loss = visibility.underbody_path_loss_db(pts.position_global_m[hidden], own[hidden], sensor, snapshot.vehicles,
                                             clearance, rho, radar.underbody_floor_reflection)
    clear = np.isclose(loss, -40.0 * np.log10(rho))
    return len(hidden), int(hidden.sum()), int(clear.sum()), loss


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="configs/sim/urban.yaml")
    parser.add_argument("--scenes", type=int, default=2)
    parser.add_argument("--seconds", type=float, default=12.0)
    args = parser.parse_args()
    cfg = load_sim_config(args.config, [f"scene_seconds={args.seconds}"])
    radar, rng = cfg.rig.radar, np.random.default_rng(0)
    rows, losses = [], []
    for scene in range(args.scenes):
        traffic = scene_traffic(cfg, scene)
        for timestamp_us, sensor, _ in scene_plan(cfg, scene).events():
            if sensor == "radar":
                snapshot = traffic.snapshot(timestamp_us)
                *counts, loss = sweep_counts(snapshot, radar, rng)
                rows.append((snapshot.ego.speed_mps, *counts))
                losses.append(loss)
    a = np.array(rows, dtype=float)
    print(f"{args.config}: {len(a)} sweeps; fixed model: underbody_probability {radar.underbody_probability}, "
          f"underbody_loss_db {radar.underbody_loss_db}")
    for lo, hi in SPEED_BINS_MPS:
        m = (a[:, 0] >= lo) & (a[:, 0] < hi)
        if m.any():
            n, hid, clear = a[m, 1].sum(), a[m, 2].sum(), a[m, 3].sum()
            loss = np.concatenate([x for x, keep in zip(losses, m) if keep])
            print(f"ego {lo:g}-{hi:g} m/s: {m.mean():.0%} of sweeps, {n / m.sum():.0f} candidates per sweep, "
                  f"hidden {hid / n:.0%}, bounce path clear for {clear / max(hid, 1):.1%} of the hidden, "
                  f"median path loss {np.median(loss) if len(loss) else float('nan'):.1f} dB")


if __name__ == "__main__":
    main()
