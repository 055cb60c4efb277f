"""The STAR-Bench pipeline's typed configuration: one `BenchConfig` per `star-vlm bench` run, validated here only.

Every section is a frozen `typedyaml.StrictModel`: an unknown or mistyped key is a `ConfigError` naming the file,
the key and the valid choices. Defaults follow the paper (N = 30 px, tau = 0.3 m, IoU 0.3, query height 0.3 m,
f_norm = 1000 px, arrow + coordinates) and the nuScenes devkit (radar filters, 1 m minimum depth).
"""
from __future__ import annotations

from pathlib import Path
from typing import Literal

import pydantic

from typedyaml import StrictModel, load_config

DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "configs" / "bench" / "default.yaml"


class RadarSection(StrictModel):
    """Which radar points are read for each keyframe."""

    channel: str = "RADAR_FRONT"
    filter: Literal["default", "all", "moving"] = "default"  # devkit defaults; no filter; dyn_prop 0, 2, 6 only
    sweeps: int = pydantic.Field(1, ge=1, le=20)  # the keyframe sweep and the sweeps-1 before it (prev links)


class ProjectionSection(StrictModel):
    """Radar -> camera projection (the devkit's `map_pointcloud_to_image` rule)."""

    camera_channel: str = "CAM_FRONT"
    min_depth_m: float = pydantic.Field(1.0, ge=0.0)  # depth along the optical axis, camera frame
    border_px: float = pydantic.Field(1.0, ge=0.0)  # keep b < u < W - b and b < v < H - b, as the devkit (b = 1)


class NeighbourFilterParams(StrictModel):
    """Filters `paper` and `any`: a neighbour within N px (original image pixels) closer by more than tau occludes."""

    radius_px: float = pydantic.Field(30.0, gt=0.0)  # N
    depth_margin_m: float = pydantic.Field(0.3, ge=0.0)  # tau


class LidarNeighboursParams(StrictModel):
    """Filter `lidar_neighbours` (Lin et al., IROS 2020): k nearest projected lidar points in a range-dependent radius."""

    neighbours: int = pydantic.Field(3, ge=1, le=32)  # k
    radius_near_px: float = pydantic.Field(14.0, gt=0.0)  # search radius at 0 m radar range
    radius_far_px: float = pydantic.Field(4.0, gt=0.0)  # ... at range_far_m and beyond (linear in between)
    tolerance_near_m: float = pydantic.Field(5.0, ge=0.0)  # depth agreement at 0 m
    tolerance_far_m: float = pydantic.Field(16.0, ge=0.0)  # ... at range_far_m and beyond
    range_far_m: float = pydantic.Field(100.0, gt=0.0)
    agree_fraction: float = pydantic.Field(0.5, gt=0.0, le=1.0)  # kept if at least this share of the k agree
    sweeps: int = pydantic.Field(1, ge=1, le=20)  # lidar sweeps accumulated (the keyframe sweep and earlier ones)


class LidarDepthParams(StrictModel):
    """Filter `lidar_depth`: z-test of each radar point against the nearest lidar depth around its pixel."""

    sweeps: int = pydantic.Field(1, ge=1, le=20)  # keyframe lidar sweep + (sweeps - 1) earlier ones (RC-PDA style)
    move_with_boxes: bool = False  # carry lidar points inside annotated boxes with the box velocity to the camera time
    window_px: float = pydantic.Field(8.0, gt=0.0)  # half-size of the square around the radar pixel
    depth_margin_m: float = pydantic.Field(4.0, ge=0.0)  # a lidar point nearer than radar depth - margin is "closer"
    min_lidar_points: int = pydantic.Field(2, ge=1)  # occluded when at least this many closer lidar points


class BoxesParams(StrictModel):
    """Filter `boxes`: a point whose camera ray enters an annotated box it is not on, more than the margin before the
    point, is occluded."""

    depth_margin_m: float = pydantic.Field(2.0, ge=0.0)  # along the ray: entry point vs the radar point
    on_box_margin_m: float = pydantic.Field(0.5, ge=0.0)  # "on a box": inside its footprint grown by this


class DopplerParams(StrictModel):
    """Filter `doppler`: the compensated radial velocity must match static scenery or a box the point lies on."""

    velocity_tolerance_mps: float = pydantic.Field(0.5, gt=0.0)
    box_margin_m: float = pydantic.Field(1.0, ge=0.0)  # footprint inflation when testing "lies on a box"


class LidarSurfaceParams(StrictModel):
    """Filter `lidar_surface` (docs/FILTERS.md): a lidar surface at the point's ground-plane position, seen by the
    camera over the lidar and box occluders on its ray (`seen_fraction`); a static-looking point persistent over
    earlier radar sweeps; strict Doppler; `boxes` for a point on a box."""

    bev_radius_m: float = pydantic.Field(0.4, gt=0.0)  # ground-plane search radius at 0 m radar range ...
    bev_radius_per_m: float = pydantic.Field(0.02, ge=0.0)  # ... growing by this per metre of range ...
    bev_radius_max_m: float = pydantic.Field(1.5, gt=0.0)  # ... up to this
    min_surface_points: int = pydantic.Field(1, ge=0)  # fewer non-ground lidar points in the radius: free space
    keep_beyond_lidar: bool = False  # a point farther than the lidar reaches on its bearing is not dropped for that
    beyond_bearing_deg: float = pydantic.Field(1.0, gt=0.0, le=10.0)  # bearing bins of that reach (and the 2 beside)
    beyond_margin_m: float = pydantic.Field(2.0, ge=0.0)  # farther than the reach by more than this
    visible_fraction: float = pydantic.Field(0.0, ge=0.0, le=1.0)  # share of them the camera must see (0: not tested)
    cell_px: float = pydantic.Field(4.0, gt=0.0)  # z-buffer cell, original image pixels
    window_cells: tuple[int, int] = (3, 9)  # (u, v) cells the z-buffer minimum spreads over (rings are ~30 px apart)
    depth_margin_m: float = pydantic.Field(0.5, ge=0.0)  # a lidar point this much deeper than the z-buffer is hidden
    depth_margin_rel: float = pydantic.Field(0.02, ge=0.0)  # ... plus this share of its depth
    history_sweeps: int = pydantic.Field(12, ge=1, le=30)  # earlier radar sweeps searched for the same static point
    persistence_radius_m: float = pydantic.Field(0.3, gt=0.0)  # global x-y search radius at 0 m range ...
    persistence_radius_per_m: float = pydantic.Field(0.01, ge=0.0)  # ... growing by this per metre of range
    min_persistent_sweeps: int = pydantic.Field(0, ge=0)  # earlier sweeps with a static detection there (0: no test)
    seen_fraction: float = pydantic.Field(0.5, ge=0.0, le=1.0)  # share of its surface's heights in view (0: no test)
    max_time_offset_s: float = pydantic.Field(0.04, ge=0.0)  # radar sweep vs camera: half the ARS 408's 13 Hz period
    shadow_bearing_deg: float = pydantic.Field(0.2, gt=0.0, le=10.0)  # occluders: the ray's bearing bin, 2 beside
    lidar_ring_spacing_deg: float = pydantic.Field(1.33, ge=0.0)  # an occluder's top: up to one ring over its lidar
    shadow_margin_m: float = pydantic.Field(2.0, ge=0.0)  # the ray is tested up to the point's distance - this
    shadow_reach_m: float = pydantic.Field(80.0, gt=0.0)  # and no farther than this from the camera
    doppler: DopplerParams = DopplerParams()
    boxes: BoxesParams = BoxesParams()


class CombinedParams(StrictModel):
    """Filter `combined`: boxes (except strong returns), doppler and, where the sample has LIDAR_TOP, lidar_depth;
    a point is kept only if every test keeps it."""

    strong_return_rcs_dbsm: float | None = 10.0  # boxes never occlude a return this strong (null: no exemption)
    boxes: BoxesParams = BoxesParams()
    doppler: DopplerParams = DopplerParams()
    lidar_depth: LidarDepthParams = LidarDepthParams()
    use_lidar: Literal["auto", "always", "never"] = "auto"  # auto: only where the batch's samples have LIDAR_TOP


FILTER_NAMES = ("paper", "any", "none", "off", "lidar_neighbours", "lidar_depth", "boxes", "doppler", "combined",
                "lidar_surface")


class FilterSection(StrictModel):
    """The radar occlusion filter (star_vlm.filters registry): `name` selects, each filter reads its own params."""

    name: Literal[FILTER_NAMES] = "paper"  # off = none: keep every projected point
    paper: NeighbourFilterParams = NeighbourFilterParams()
    any: NeighbourFilterParams = NeighbourFilterParams()
    lidar_neighbours: LidarNeighboursParams = LidarNeighboursParams()
    lidar_depth: LidarDepthParams = LidarDepthParams()
    boxes: BoxesParams = BoxesParams()
    doppler: DopplerParams = DopplerParams()
    combined: CombinedParams = CombinedParams()
    lidar_surface: LidarSurfaceParams = LidarSurfaceParams()


class AnnoSection(StrictModel):
    """STAR-Bench-anno: which boxes, the IoU filter and the query point."""

    category_prefixes: tuple[str, ...] = ("vehicle.", "human.pedestrian.")
    iou_threshold: float = pydantic.Field(0.3, gt=0.0, le=1.0)
    query_height_m: float = pydantic.Field(0.3, ge=0.0)  # above the box bottom
    moving_speed_threshold_mps: float = pydantic.Field(0.5, ge=0.0)  # used only when no attribute decides


class EgoSection(StrictModel):
    """Where the ego-velocity label comes from."""

    source: Literal["auto", "poses", "can_bus"] = "auto"  # auto: CAN bus expansion when present, else poses


class FramesSection(StrictModel):
    """Temporal input: K consecutive camera frames ending at the keyframe."""

    count: int = pydantic.Field(3, ge=1, le=32)  # K
    stride: int = pydantic.Field(2, ge=1, le=12)  # camera sample_data steps between used frames
    at_scene_start: Literal["skip", "repeat"] = "skip"  # too few previous frames: skip the keyframe or repeat the oldest


class ImageSection(StrictModel):
    """Focal-length unification and image encoding."""

    f_norm_px: float = pydantic.Field(1000.0, gt=0.0)
    jpeg_quality: int = pydantic.Field(95, ge=1, le=100)
    # Shrinking filter: bilinear is 6x faster than OpenCV's area filter at nuScenes' s = 0.79 and differs from it by
    # 0.2 grey levels on average (below the JPEG noise); "area" for the earlier output.
    resize: Literal["linear", "area"] = "linear"


class MarkerSection(StrictModel):
    """The red arrow whose tip is at the queried pixel, sizes at the working resolution."""

    length_px: int = pydantic.Field(40, ge=6, le=400)
    head_px: int = pydantic.Field(14, ge=3, le=200)
    thickness_px: int = pydantic.Field(3, ge=1, le=20)
    color_rgb: tuple[int, int, int] = (255, 0, 0)

    @pydantic.model_validator(mode="after")
    def _head_fits(self) -> "MarkerSection":
        if self.head_px >= self.length_px:
            raise ValueError(f"marker.head_px ({self.head_px}) must be below marker.length_px ({self.length_px})")
        if any(not 0 <= c <= 255 for c in self.color_rgb):
            raise ValueError(f"marker.color_rgb must be three values in 0..255, got {self.color_rgb}")
        return self


class PromptSection(StrictModel):
    """Question wording and which tasks are written."""

    pixel_reference: Literal["arrow_and_coords", "arrow", "coords"] = "arrow_and_coords"
    tasks: tuple[Literal["motion", "radial_velocity", "ego_velocity"], ...] = (
        "motion",
        "radial_velocity",
        "ego_velocity",
    )
    sources: tuple[Literal["radar", "anno"], ...] = ("radar", "anno")


class SplitSection(StrictModel):
    """Train / eval split: nuScenes rule for real versions, by scene with a seed for others."""

    mode: Literal["auto", "nuscenes", "by_scene"] = "auto"
    seed: int = 0
    eval_fraction: float = pydantic.Field(0.2, ge=0.0, le=1.0)


class PerturbationSection(StrictModel):
    """Deliberate calibration errors of the radar used by the pipeline (stress sweeps); all zero = as recorded.

    Applied when the loader reads each radar sweep: the radar -> ego calibration gets an extra yaw about the radar's
    z axis and a translation added in the ego frame; with a time offset the pipeline takes the sweep as captured
    `radar_time_offset_ms` later than its timestamp (ego pose interpolated along the radar's sample_data chain).
    """

    radar_yaw_error_deg: float = pydantic.Field(0.0, ge=-45.0, le=45.0)
    radar_translation_error_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # ego frame
    radar_time_offset_ms: float = pydantic.Field(0.0, ge=-500.0, le=500.0)

    @property
    def active(self) -> bool:
        return bool(self.radar_yaw_error_deg or any(self.radar_translation_error_m) or self.radar_time_offset_ms)


class BenchConfig(StrictModel):
    """A whole `star-vlm bench` run."""

    radar: RadarSection = RadarSection()
    projection: ProjectionSection = ProjectionSection()
    filter: FilterSection = FilterSection()
    anno: AnnoSection = AnnoSection()
    ego: EgoSection = EgoSection()
    frames: FramesSection = FramesSection()
    image: ImageSection = ImageSection()
    marker: MarkerSection = MarkerSection()
    prompt: PromptSection = PromptSection()
    split: SplitSection = SplitSection()
    perturbation: PerturbationSection = PerturbationSection()


def load_bench_config(path: str | Path = DEFAULT_CONFIG, overrides: list[str] | None = None) -> BenchConfig:
    """Load a bench YAML and `key.path=value` overrides into a validated BenchConfig."""
    return load_config(BenchConfig, path, overrides)
