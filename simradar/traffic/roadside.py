"""Road geometry (asphalt, lane markings, guardrail lines) and static scenery boxes from a highway-env network.

Everything is sampled from the lanes' own geometry (straight, sine and circular lanes alike), lifted to the
global frame (y flipped) and restricted to a region of interest around the ego's path.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
from highway_env.road.lane import AbstractLane, LineType, StraightLane
from highway_env.road.road import RoadNetwork

from simradar.traffic.config import SceneryConfig, TrafficConfig
from simradar.world import Boxes, LaneMarking, RoadGeometry

STRAIGHT_STEP_M, CURVE_STEP_M = 20.0, 2.0
LEFT_VERGE_M = 0.75  # paved strip beyond a left road edge
GUARDRAIL_WIDTH_M, POST_WIDTH_M, SIGN_DEPTH_M = 0.2, 0.12, 0.08
GUARDRAIL_RGB, POST_RGB, SIGN_RGB = (175, 178, 182), (115, 115, 120), (25, 85, 190)

Roi = Callable[[np.ndarray], np.ndarray]  # (M, 2) highway-env points -> (M,) bool


def _samples(lane: AbstractLane) -> np.ndarray:
    step = STRAIGHT_STEP_M if type(lane) is StraightLane else CURVE_STEP_M
    return np.unique(np.append(np.arange(0.0, lane.length, step), lane.length))


def _points(lane: AbstractLane, s_m: np.ndarray, lateral_m: float) -> np.ndarray:
    return np.array([lane.position(s, lateral_m) for s in s_m])


def _runs(mask: np.ndarray) -> list[slice]:
    """Maximal runs of True of length >= 2."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    return [slice(a, b) for a, b in zip(edges[::2], edges[1::2]) if b - a >= 2]


def _lift(points_hw: np.ndarray) -> np.ndarray:
    """(M, 2) highway-env points -> (M, 3) global points on the ground."""
    return np.column_stack([points_hw[:, 0], -points_hw[:, 1], np.zeros(len(points_hw))])


def _extents(lane: AbstractLane, shoulder_m: float) -> tuple[float, float]:
    left = LEFT_VERGE_M if lane.line_types[0] == LineType.CONTINUOUS_LINE else 0.0
    right = shoulder_m if lane.line_types[1] == LineType.CONTINUOUS_LINE else 0.0
    return left, right


def build_road(network: RoadNetwork, cfg: TrafficConfig, roi: Roi) -> RoadGeometry:
    """Asphalt polygons, markings and guardrail polylines of every lane, inside `roi`."""
    polygons, markings, rails = [], [], []
    for lane in network.lanes_list():
        s = _samples(lane)
        half = lane.width_at(0.0) / 2
        left, right = _extents(lane, cfg.shoulder_width_m)
        centre = _points(lane, s, 0.0)
        for run in _runs(roi(centre)):
            s_run = s[run]
            chunk = len(s_run) if type(lane) is StraightLane else 3
            for a in range(0, len(s_run) - 1, chunk - 1):
                part = s_run[a:a + chunk]
                outline = np.vstack([_points(lane, part, -half - left), _points(lane, part[::-1], half + right)])
                polygons.append(_lift(outline))
            for side, sign in ((0, -1.0), (1, 1.0)):
                kind = lane.line_types[side]
                if kind == LineType.NONE:
                    continue
                line = _lift(_points(lane, s_run, sign * half))
                markings.append(LaneMarking(line, "dashed" if kind == LineType.STRIPED else "solid"))
                if kind == LineType.CONTINUOUS_LINE and cfg.scenery.guardrails:
                    offset = (left if side == 0 else right) + cfg.scenery.guardrail_offset_m
                    rails.append(_lift(_points(lane, s_run, sign * (half + offset))))
    return RoadGeometry(tuple(polygons), tuple(markings), tuple(rails))


def _resample(polyline_m: np.ndarray, spacing_m: float) -> np.ndarray:
    """(K, 3) points at arc-length multiples of `spacing_m` along a (M, 3) polyline (ends included)."""
    seg = np.linalg.norm(np.diff(polyline_m, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    count = max(int(np.floor(arc[-1] / spacing_m)), 1)
    targets = np.append(np.arange(count + 1) * spacing_m, arc[-1]) if arc[-1] - count * spacing_m > 0.5 \
        else np.arange(count + 1) * spacing_m
    targets = np.minimum(targets, arc[-1])
    return np.column_stack([np.interp(targets, arc, polyline_m[:, k]) for k in range(3)])


def _boxes(prefix: str, category: str, centres, sizes, yaws, rgb, rcs, start: int) -> Boxes:
    n = len(centres)
    return Boxes(
        tuple(f"scenery/{prefix}/{start + i:04d}" for i in range(n)), (category,) * n,
        np.asarray(centres, float).reshape(n, 3), np.asarray(sizes, float).reshape(n, 3),
        np.asarray(yaws, float).reshape(n), np.zeros((n, 3)), np.zeros(n),
        np.tile(np.array(rgb, np.uint8), (n, 1)), np.full(n, rcs, float),
    )


def build_scenery(road: RoadGeometry, cfg: SceneryConfig) -> Boxes:
    """Guardrail segments, posts and signs along the guardrail lines of `road` (global frame)."""
    rail_parts, post_parts, sign_parts = [], [], []
    counts = {"guardrail": 0, "post": 0, "sign": 0}
    bottom, top = cfg.guardrail_height_m
    for line in road.guardrail_lines_global_m:
        knots = _resample(line, cfg.guardrail_segment_m)
        delta = np.diff(knots, axis=0)
        length = np.linalg.norm(delta, axis=1)
        keep = length > 0.1
        mid = (knots[1:] + knots[:-1])[keep] / 2
        mid[:, 2] = (bottom + top) / 2
        yaw = np.arctan2(delta[keep, 1], delta[keep, 0])
        sizes = np.column_stack([np.full(len(mid), GUARDRAIL_WIDTH_M), length[keep], np.full(len(mid), top - bottom)])
        rail_parts.append(_boxes("guardrail", "static.guardrail", mid, sizes, yaw, GUARDRAIL_RGB,
                                 cfg.guardrail_rcs_dbsm, counts["guardrail"]))
        counts["guardrail"] += len(mid)
        posts = _resample(line, cfg.post_spacing_m)
        posts[:, 2] = cfg.post_height_m / 2
        size = (POST_WIDTH_M, POST_WIDTH_M, cfg.post_height_m)
        post_parts.append(_boxes("post", "static.post", posts, np.tile(size, (len(posts), 1)), np.zeros(len(posts)),
                                 POST_RGB, cfg.post_rcs_dbsm, counts["post"]))
        counts["post"] += len(posts)
        signs = _resample(line, cfg.sign_spacing_m)[1:-1]
        if len(signs) and len(mid):
            nearest = np.argmin(np.linalg.norm(signs[:, None, :2] - mid[None, :, :2], axis=-1), axis=1)
            w, h = cfg.sign_size_wh_m
            plates = signs.copy()
            plates[:, 2] = cfg.sign_bottom_m + h / 2
            sign_parts.append(_boxes("sign", "static.sign", plates, np.tile((w, SIGN_DEPTH_M, h), (len(signs), 1)),
                                     yaw[nearest], SIGN_RGB, cfg.sign_rcs_dbsm, counts["sign"]))
            counts["sign"] += len(signs)
            poles = signs.copy()
            poles[:, 2] = cfg.sign_bottom_m / 2
            post_parts.append(_boxes("post", "static.post", poles,
                                     np.tile((POST_WIDTH_M, POST_WIDTH_M, cfg.sign_bottom_m), (len(poles), 1)),
                                     np.zeros(len(poles)), POST_RGB, cfg.post_rcs_dbsm, counts["post"]))
            counts["post"] += len(poles)
    return Boxes.concatenate(rail_parts + post_parts + sign_parts)
