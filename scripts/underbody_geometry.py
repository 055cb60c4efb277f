"""How many radar scatterers hidden by a vehicle have a clear specular ground-bounce path, against the rig's
`underbody_probability` (the share of hidden points the radar model lets return under the blocker).

The bounce path sensor -> road -> point (flat road at global z = 0) is, by the image method, the straight line from
the mirrored sensor (z -> -z) to the point: its part above the road is the path's second leg, its part below the
road mirrors the first leg. So the path clears every vehicle body iff that line avoids every body (between its
ground clearance and its roof) and every body's mirror image below the road. Both tests use the radar's own line of
sight (`simradar.radar.visibility.hidden_by_vehicles`).

    .venv/bin/python scripts/underbody_geometry.py [--config configs/sim/urban.yaml] [--scenes 2] [--seconds 12]

Prints, per ego-speed bin, the radar sweeps' mean candidate points in the field of view, the share hidden by a
vehicle, and the share of the hidden ones whose bounce path is clear.
"""
from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from simradar.config import load_sim_config
from simradar.generate import scene_plan, scene_traffic
from simradar.radar import detection, visibility
from simradar.radar.model import _surface_points
from simradar.world import KIND_VEHICLE, Boxes

SPEED_BINS_MPS = ((0.0, 0.3), (0.3, 5.0), (5.0, 99.0))


def mirrored_bodies(vehicles: Boxes, clearance_m: float) -> Boxes:
    """The vehicles' bodies [bottom + clearance, roof] mirrored below the road, as boxes with no clearance."""
    cz, h = vehicles.center_global_m[:, 2], vehicles.size_wlh_m[:, 2]
    return dataclasses.replace(vehicles, center_global_m=np.c_[vehicles.center_global_m[:, :2], -(cz + clearance_m / 2)],
                               size_wlh_m=np.c_[vehicles.size_wlh_m[:, :2], h - clearance_m])


def sweep_counts(snapshot, radar, rng) -> tuple[int, int, int]:
    """(candidates in the field of view, hidden by a vehicle, hidden with a clear ground-bounce path)."""
    radar_to_global = snapshot.ego.pose.compose(radar.extrinsic)
    global_to_radar = radar_to_global.inverse()
    sensor = radar_to_global.translation_m
    pts = _surface_points(snapshot, radar, sensor, global_to_radar, rng)
    p = global_to_radar.apply(pts.position_global_m)
    r, az = detection.range_azimuth(p)
    pts = pts.take(np.isfinite(detection.beam(r, az, radar, detection.elevation_rad(p))[0]))
    own = np.where(pts.kind == KIND_VEHICLE, pts.body, -1)
    clearance = radar.vehicle_ground_clearance_m
    hidden = visibility.hidden_by_vehicles(pts.position_global_m, own, sensor, snapshot.vehicles, clearance)
    mirror = np.array([sensor[0], sensor[1], -sensor[2]])
    above = visibility.hidden_by_vehicles(pts.position_global_m, own, mirror, snapshot.vehicles, clearance)
    below = visibility.hidden_by_vehicles(pts.position_global_m, own, mirror,
                                          mirrored_bodies(snapshot.vehicles, clearance), 0.0)
    return len(hidden), int(hidden.sum()), int((hidden & ~above & ~below).sum())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="configs/sim/urban.yaml")
    parser.add_argument("--scenes", type=int, default=2)
    parser.add_argument("--seconds", type=float, default=12.0)
    args = parser.parse_args()
    cfg = load_sim_config(args.config, [f"scene_seconds={args.seconds}"])
    radar, rng = cfg.rig.radar, np.random.default_rng(0)
    rows = []
    for scene in range(args.scenes):
        traffic = scene_traffic(cfg, scene)
        for timestamp_us, sensor, _ in scene_plan(cfg, scene).events():
            if sensor == "radar":
                snapshot = traffic.snapshot(timestamp_us)
                rows.append((snapshot.ego.speed_mps, *sweep_counts(snapshot, radar, rng)))
    a = np.array(rows, dtype=float)
    print(f"{args.config}: {len(a)} sweeps; model underbody_probability {radar.underbody_probability}")
    for lo, hi in SPEED_BINS_MPS:
        m = (a[:, 0] >= lo) & (a[:, 0] < hi)
        if m.any():
            n, hid, clear = a[m, 1].sum(), a[m, 2].sum(), a[m, 3].sum()
            print(f"ego {lo:g}-{hi:g} m/s: {m.mean():.0%} of sweeps, {n / m.sum():.0f} candidates per sweep, "
                  f"hidden {hid / n:.0%}, bounce path clear for {clear / max(hid, 1):.1%} of the hidden")


if __name__ == "__main__":
    main()
