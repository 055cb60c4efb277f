"""The statistics `star-vlm compare` measures on each dataset: name, unit, kind and what one sample is.

Numeric statistics are compared by Wasserstein-1 (in their unit) and the two-sample KS statistic; categorical ones
(unordered classes) by the total variation distance of their class fractions. Names say the unit.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from star_vlm.errors import StarVLMError


@dataclass(frozen=True)
class Statistic:
    name: str
    unit: str  # unit of one sample ('count', 'm', 'deg', ...); 'class' for categorical statistics
    kind: Literal["numeric", "categorical"]
    sample: str  # what one sample is
    group: str  # report section


def _n(name: str, unit: str, sample: str, group: str) -> Statistic:
    return Statistic(name, unit, "numeric", sample, group)


def _c(name: str, sample: str, group: str) -> Statistic:
    return Statistic(name, "class", "categorical", sample, group)


STATISTICS: tuple[Statistic, ...] = (
    _n("radar.points_raw_per_keyframe_count", "count", "radar points of a keyframe's sweeps, no filter", "radar density"),
    _n("radar.points_filtered_per_keyframe_count", "count", "after the configured radar filter (devkit defaults)",
       "radar density"),
    _n("radar.points_in_image_per_keyframe_count", "count", "filtered points projected inside the camera image",
       "radar density"),
    _n("radar.points_unoccluded_per_keyframe_count", "count", "points in the image kept by the occlusion filter",
       "radar density"),
    _n("radar.range_m", "m", "range sqrt(x^2 + y^2) of a filtered point, radar frame", "radar points"),
    _n("radar.azimuth_deg", "deg", "azimuth atan2(y, x) of a filtered point, radar frame", "radar points"),
    _n("radar.rcs_dbsm", "dBsm", "RCS of a filtered point", "radar points"),
    _n("radar.radial_velocity_mps", "m/s", "(x vx + y vy) / r of a filtered point (raw, relative to the radar)",
       "radar points"),
    _n("radar.radial_velocity_comp_mps", "m/s", "(x vx_comp + y vy_comp) / r of a filtered point (ego-compensated)",
       "radar points"),
    _c("radar.dyn_prop", "dyn_prop code of a filtered point", "radar points"),
    _n("radar.in_image_depth_m", "m", "camera-frame depth of a point projected inside the image", "radar points"),
    _c("labels.radar_motion", "motion label (dyn_prop rule) of a point in the image", "labels"),
    _c("labels.anno_motion", "motion label of a box that the IoU filter keeps with its query point in the image",
       "labels"),
    _n("ego.speed_mps", "m/s", "ego speed at a keyframe camera (pipeline ego label source)", "ego"),
    _n("ego.yaw_rate_degps", "deg/s", "ego yaw rate at a keyframe camera, ego-pose differences of its neighbours",
       "ego"),
    _c("annotations.category", "category of an annotation (configured category prefixes)", "annotations"),
    _c("annotations.attribute", "motion attribute of an annotation ('none' without one)", "annotations"),
    _n("annotations.distance_m", "m", "camera origin to the query point of an annotation", "annotations"),
    _c("qa.radar.motion", "label of a radar motion question", "QA labels"),
    _n("qa.radar.radial_velocity_mps", "m/s", "label of a radar radial-velocity question", "QA labels"),
    _c("qa.anno.motion", "label of an anno motion question", "QA labels"),
    _n("qa.anno.radial_velocity_mps", "m/s", "label of an anno radial-velocity question", "QA labels"),
    _n("qa.ego.ego_velocity_mps", "m/s", "label of an ego-velocity question", "QA labels"),
    _n("radar.keyframe_raw_count", "count", "points of a keyframe pcd of the radar channel, no filter (from its size "
       "when a size list is given)", "radar files"),
    _c("radar.keyframe_at_cap", "whether a keyframe pcd holds the 125-cluster cap ('at_cap') or fewer", "radar files"),
    _n("radar.raw.range_m", "m", "range of a raw point (every point of the pcds read, no filter)", "radar files"),
    _n("radar.raw.rcs_dbsm", "dBsm", "RCS of a raw point", "radar files"),
    _c("radar.raw.default_filter", "devkit default filters' verdict on a raw point ('kept' / 'dropped')",
       "radar files"),
    *(_c(f"radar.raw.{f}", f"{f} code of a raw point", "radar files") for f in (
        "invalid_state", "ambig_state", "dyn_prop", "pdh0", "x_rms", "y_rms", "vx_rms", "vy_rms")),
)
BY_NAME = {s.name: s for s in STATISTICS}
RADAR_FILE_STATISTICS = tuple(s.name for s in STATISTICS if s.name.startswith("radar.") and "in_image" not in s.name
                              and "unoccluded" not in s.name)
RAW_FILE_STATISTICS = tuple(s.name for s in STATISTICS if s.group == "radar files")  # computable from loose pcds


def statistic(name: str) -> Statistic:
    """The catalogue entry of `name`; StarVLMError naming the valid names if there is none."""
    if name not in BY_NAME:
        raise StarVLMError(f"unknown statistic '{name}'; valid: {', '.join(BY_NAME)}")
    return BY_NAME[name]
