"""Published figures of real nuScenes radar data (../shared/reference/nuscenes-radar-facts.md), by the statistic
they approximate, so the report can show them beside both datasets when no real data is at hand.

Each entry: which summary it is (`mean`, `std` or a class `fraction`), value, unit, source and how well it matches
the statistic as measured here (RADAR_FRONT only, keyframe sweep).
"""
from __future__ import annotations

REFERENCES: dict[str, list[dict]] = {
    "radar.points_filtered_per_keyframe_count": [
        {"quantity": "mean", "value": 196.8, "unit": "count",
         "source": "v1.0-mini, one sweep per radar, default filters (second-hand)",
         "match": "all five radars summed; RADAR_FRONT alone (measured here) is the densest single share"},
    ],
    "radar.in_image_depth_m": [
        {"quantity": "mean", "value": 41.9, "unit": "m", "source": "val split, CenterFusion get_stats.py",
         "match": "points projected into the cameras, default filters (same definition)"},
        {"quantity": "std", "value": 25.3, "unit": "m", "source": "val split, CenterFusion get_stats.py",
         "match": "same definition"},
    ],
    "radar.rcs_dbsm": [
        {"quantity": "mean", "value": 6.7, "unit": "dBsm", "source": "val split, CenterFusion get_stats.py",
         "match": "points projected into the cameras (here: all filtered points)"},
        {"quantity": "std", "value": 6.7, "unit": "dBsm", "source": "val split, CenterFusion get_stats.py",
         "match": "points projected into the cameras (here: all filtered points)"},
    ],
    "radar.radial_velocity_comp_mps": [
        {"quantity": "mean", "value": 0.0, "unit": "m/s", "source": "val split, CenterFusion get_stats.py",
         "match": "compensated velocity 'near 0 on average', std 0.6-1.5 m/s (most returns static scenery)"},
    ],
    "radar.dyn_prop": [
        {"quantity": "mean_code", "value": 1.84, "unit": "code", "source": "val split, CenterFusion get_stats.py",
         "match": "points projected into the cameras, default filters (mostly stationary)"},
    ],
    "annotations.attribute": [
        {"quantity": "fraction:vehicle.parked", "value": 0.52, "unit": "fraction",
         "source": "v1.0-mini vehicle attributes (second-hand, devkit list_attributes)",
         "match": "vehicle annotations only; pedestrian attributes counted here too"},
        {"quantity": "fraction:vehicle.moving", "value": 0.30, "unit": "fraction", "source": "same", "match": "same"},
        {"quantity": "fraction:vehicle.stopped", "value": 0.17, "unit": "fraction", "source": "same", "match": "same"},
    ],
}
