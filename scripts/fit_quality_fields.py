"""Offline fit of the radar's SNR-referred quality-field parameters to the shares of real sweeps.

The parameters are fits, not physics (configs/rig/nuscenes.yaml says which): `ambiguity_snr_db` and the *_rms floors
and scales of `simradar/radar/fields.py`. The objective is the summed total variation between simulated and real
shares of ambig_state, x_rms, y_rms and vx_rms, over snapshots of each sim config (same snapshots and random stream
for every candidate); the search is a grid over the values given per parameter. `simradar calibrate` does the same
through whole generated datasets and `star-vlm compare`; this script only re-runs the radar, so a grid of a few
dozen candidates takes minutes.

    .venv/bin/python scripts/fit_quality_fields.py --real ../shared/reference/real-nuscenes/radar \
        --grid position_rms_floor_m=0.55,0.62,0.68 --grid range_rms_snr_scale=3,6,10,16
"""
from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np
from nuscenes.utils.data_classes import RadarPointCloud

from simradar.config import load_sim_config
from simradar.generate import scene_plan, scene_traffic
from simradar.radar.fields import PCD_FIELDS
from simradar.radar.model import simulate_sweep
from star_vlm.compare import distances

FIELDS = ("ambig_state", "x_rms", "y_rms", "vx_rms")


def real_fields(folder: Path) -> dict[str, np.ndarray]:
    """The quality codes of every point of every real .pcd in `folder` (no filter)."""
    RadarPointCloud.disable_filters()
    index = {name: i for i, (name, _) in enumerate(PCD_FIELDS)}
    clouds = [RadarPointCloud.from_file(str(p)).points for p in sorted(folder.glob("*.pcd"))]
    if not clouds:
        raise SystemExit(f"{folder}: no .pcd files")
    return {f: np.concatenate([c[index[f]] for c in clouds]).astype(int) for f in FIELDS}


def radar_snapshots(config: str, scenes: int, seconds: float, every: int):
    """(radar config, snapshots at every `every`-th radar time) of the first `scenes` scenes of a sim config."""
    cfg = load_sim_config(config, [f"scene_seconds={seconds}"])
    snaps = []
    for s in range(scenes):
        traffic = scene_traffic(cfg, s)
        times = [t for t, sensor, _ in scene_plan(cfg, s).events() if sensor == "radar"]
        snaps += [traffic.snapshot(t) for t in times[::every]]
    return cfg.rig.radar, snaps


def total_variation(a: np.ndarray, b: np.ndarray) -> float:
    """Total variation between the code shares of two samples, as `star-vlm compare` measures it."""
    codes = sorted(set(np.union1d(a, b).tolist()))
    return distances.total_variation(distances.fractions(a, codes), distances.fractions(b, codes))


def gap(params: dict[str, float], domains, real: dict[str, np.ndarray]) -> tuple[float, list[dict[str, float]]]:
    """Summed total variation over domains and fields, and the per-field gaps of each domain."""
    per_domain = []
    for radar, snaps in domains:
        candidate = radar.model_copy(update=params)
        rng = np.random.default_rng(0)
        sim = np.concatenate([simulate_sweep(s, candidate, rng).fields for s in snaps])
        per_domain.append({f: total_variation(sim[f].astype(int), real[f]) for f in FIELDS})
    return sum(sum(d.values()) for d in per_domain), per_domain


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--real", type=Path, required=True, help="folder of real radar .pcd files")
    ap.add_argument("--configs", nargs="+", default=["configs/sim/urban.yaml", "configs/sim/highway.yaml"])
    ap.add_argument("--scenes", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=12.0)
    ap.add_argument("--every", type=int, default=8, help="use every n-th radar sweep")
    ap.add_argument("--grid", action="append", required=True, help="NAME=v1,v2,...: values of one rig.radar parameter")
    args = ap.parse_args()
    grid = {k: [float(v) for v in vals.split(",")] for k, vals in (g.split("=", 1) for g in args.grid)}
    real = real_fields(args.real)
    domains = [radar_snapshots(c, args.scenes, args.seconds, args.every) for c in args.configs]
    results = []
    for values in itertools.product(*grid.values()):
        params = dict(zip(grid, values))
        total, per_domain = gap(params, domains, real)
        results.append((total, params, per_domain))
        print(f"{total:.3f}  {params}", flush=True)
    total, params, per_domain = min(results, key=lambda r: r[0])
    print(f"best {total:.3f}: {params}")
    for config, gaps in zip(args.configs, per_domain):
        print(f"  {config}: " + ", ".join(f"{f} {g:.3f}" for f, g in gaps.items()))


if __name__ == "__main__":
    main()
