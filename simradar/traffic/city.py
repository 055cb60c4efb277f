"""Kerbside city scenery of the urban street: building fronts, street lights, signs, signal poles, Jersey barriers,
and the street furniture that gives a city radar most of its static returns: kerb stones, trees, bins, hydrants,
bollards and guard railings at the corners.

Everything stands on the sidewalks (between the kerb and the building line) or, for barriers, on the parking
strip of the kerb stretches that `plan_kerbs` marks as closed; parked vehicles fill the other stretches
(simulation.py). Buildings are few long boxes (one per building, 12-45 m), so a block side is 3-6 boxes. Inputs are
in the highway-env frame (y right); the Boxes and wall lines come out in the global frame (y flipped).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simradar.traffic.config import CitySceneryConfig
from simradar.traffic.urban import NO_PARKING_M, Street
from simradar.world import Boxes

BUILDING_RGB = ((176, 168, 152), (150, 150, 156), (158, 96, 76), (204, 198, 186), (112, 118, 128), (186, 176, 140))
POLE_RGB, SIGNAL_RGB, SIGN_RGB, POST_RGB = (92, 96, 102), (28, 30, 32), (30, 90, 180), (120, 120, 126)
BARRIER_RGB = (206, 204, 196)
POLE_WIDTH_M, POST_WIDTH_M, SIGN_DEPTH_M = 0.25, 0.08, 0.06
SIGN_SIZE_WH_M, SIGN_BOTTOM_M = (0.75, 0.75), 2.1
SIGNAL_HEAD_WLH_M = (0.35, 0.30, 1.0)  # width across the street, depth along it, height
BARRIER_WIDTH_M, BARRIER_HEIGHT_M, BARRIER_GAP_M = 0.6, 0.81, 0.1  # a concrete Jersey (New Jersey) barrier
KERB_INSET_M = 0.6  # street lights, signs and signal poles stand this far behind the kerb
KERB_RGB, TREE_RGB, BIN_RGB, HYDRANT_RGB, BOLLARD_RGB, RAILING_RGB = (
    (168, 166, 160), (88, 66, 46), (44, 72, 52), (176, 30, 28), (64, 64, 68), (110, 114, 120))
KERB_WIDTH_M, KERB_HEIGHT_M, KERB_JOINT_M = 0.3, 0.15, 0.05  # granite kerb stones, 15 cm above the road
TREE_TRUNK_WH_M, TREE_INSET_M = (0.3, 3.0), 1.2  # trunk up to the crown; tree pits 1.2 m behind the kerb
BIN_WLH_M, HYDRANT_WLH_M, BOLLARD_WLH_M = (0.6, 0.6, 1.0), (0.35, 0.35, 0.75), (0.2, 0.2, 0.9)
RAILING_WIDTH_M, RAILING_HEIGHT_M = 0.05, 1.0
FURNITURE_INSET_M, BOLLARD_PITCH_M = 0.4, 1.5  # bins, hydrants, bollards and railings stand 0.4 m behind the kerb


@dataclass(frozen=True)
class KerbStretch:
    """A kerb between two intersections on side +1 (right, y > 0) or -1 (left); x range in the highway-env frame."""

    side: int
    x_from_m: float
    x_to_m: float
    closed: bool  # lined with Jersey barriers instead of parked vehicles


def plan_kerbs(street: Street, rng: np.random.Generator, x_lo_m: float, x_hi_m: float,
               barrier_share: float) -> tuple[KerbStretch, ...]:
    """Every kerb stretch in [x_lo, x_hi] on both sides, each closed with probability `barrier_share`."""
    return tuple(KerbStretch(side, a, b, bool(rng.random() < barrier_share))
                 for side in (1, -1) for a, b in street.free_kerb(x_lo_m, x_hi_m))


def _boxes(prefix: str, category: str, centres_hw, sizes, yaws_hw, rgb, rcs: float) -> Boxes:
    """Static boxes from highway-env centres (z included) and yaws, lifted to the global frame. Plates (signs,
    signal heads) have their thin side as the length axis, along the street, so that they face its traffic."""
    centres = np.asarray(centres_hw, float).reshape(-1, 3) * np.array([1.0, -1.0, 1.0])
    n = len(centres)
    colours = np.asarray(rgb, np.uint8).reshape(-1, 3)
    return Boxes(tuple(f"scenery/{prefix}/{i:04d}" for i in range(n)), (category,) * n, centres,
                 np.asarray(sizes, float).reshape(n, 3), -np.asarray(yaws_hw, float).reshape(n), np.zeros((n, 3)),
                 np.zeros(n), np.broadcast_to(colours, (n, 3)).copy(), np.full(n, rcs, float))


def _buildings(street: Street, cfg: CitySceneryConfig, rng: np.random.Generator, x_lo_m: float, x_hi_m: float):
    """Building boxes along both building lines, block by block, and their street-facing facade lines."""
    centres, sizes, colours, walls = [], [], [], []
    for side in (1, -1):
        front_y = street.kerb_y_m(side) + side * street.sidewalk_width_m
        for a, b in street.free_kerb(x_lo_m, x_hi_m):
            a = max(a - NO_PARKING_M, x_lo_m) if a > x_lo_m else a  # buildings reach closer to the corner than
            b = min(b + NO_PARKING_M, x_hi_m) if b < x_hi_m else b  # parked vehicles
            x = a + float(rng.uniform(0.0, 2.0))
            while True:
                length = float(rng.uniform(*cfg.building_length_m))
                end = min(x + length, b)
                if end - x > 4.0:
                    depth = float(rng.uniform(*cfg.building_depth_m))
                    height = float(rng.uniform(*cfg.building_height_m))
                    centres.append([(x + end) / 2, front_y + side * depth / 2, height / 2])
                    sizes.append([depth, end - x, height])
                    colours.append(BUILDING_RGB[int(rng.integers(len(BUILDING_RGB)))])
                    walls.append(np.array([[x, -front_y, 0.0], [end, -front_y, 0.0]]))
                x = end + float(rng.uniform(*cfg.building_gap_m))
                if x >= b - 4.0:
                    break
    n = len(centres)
    boxes = _boxes("building", "static.building", centres, sizes, np.zeros(n), colours, cfg.building_rcs_dbsm)
    return boxes, tuple(walls)


def _along(stretches: tuple[KerbStretch, ...], spacing_m: float, rng: np.random.Generator) -> list[tuple[int, float]]:
    """(side, x) every `spacing_m` along each stretch, from a random start."""
    spots = []
    for k in stretches:
        for x in np.arange(k.x_from_m + float(rng.uniform(0.0, spacing_m)), k.x_to_m, spacing_m):
            spots.append((k.side, float(x)))
    return spots


def _kerbside(street: Street, cfg: CitySceneryConfig, stretches, rng: np.random.Generator) -> list[Boxes]:
    """Street lights, signs on posts, and Jersey barriers on the closed stretches."""
    parts = []
    lights = _along(stretches, cfg.pole_spacing_m, rng)
    y = [street.kerb_y_m(s) + s * KERB_INSET_M for s, _ in lights]
    parts.append(_boxes("pole", "static.pole", [[x, yy, cfg.pole_height_m / 2] for (_, x), yy in zip(lights, y)],
                        np.tile((POLE_WIDTH_M, POLE_WIDTH_M, cfg.pole_height_m), (len(lights), 1)),
                        np.zeros(len(lights)), POLE_RGB, cfg.pole_rcs_dbsm))
    signs = _along(stretches, cfg.sign_spacing_m, rng)
    w, h = SIGN_SIZE_WH_M
    ys = [street.kerb_y_m(s) + s * KERB_INSET_M for s, _ in signs]
    parts.append(_boxes("sign", "static.sign", [[x, yy, SIGN_BOTTOM_M + h / 2] for (_, x), yy in zip(signs, ys)],
                        np.tile((w, SIGN_DEPTH_M, h), (len(signs), 1)), np.zeros(len(signs)), SIGN_RGB,
                        cfg.sign_rcs_dbsm))
    parts.append(_boxes("post", "static.post", [[x, yy, SIGN_BOTTOM_M / 2] for (_, x), yy in zip(signs, ys)],
                        np.tile((POST_WIDTH_M, POST_WIDTH_M, SIGN_BOTTOM_M), (len(signs), 1)), np.zeros(len(signs)),
                        POST_RGB, cfg.post_rcs_dbsm))
    centres = []
    pitch = cfg.barrier_length_m + BARRIER_GAP_M
    for k in (k for k in stretches if k.closed):
        y_mid = street.kerb_y_m(k.side) - k.side * street.parking_width_m / 2
        count = int((k.x_to_m - k.x_from_m) // pitch)
        centres += [[k.x_from_m + (i + 0.5) * pitch, y_mid, BARRIER_HEIGHT_M / 2] for i in range(count)]
    parts.append(_boxes("barrier", "static.barrier", centres,
                        np.tile((BARRIER_WIDTH_M, cfg.barrier_length_m, BARRIER_HEIGHT_M), (len(centres), 1)),
                        np.zeros(len(centres)), BARRIER_RGB, cfg.barrier_rcs_dbsm))
    return parts


def _signals(street: Street, cfg: CitySceneryConfig, x_lo_m: float, x_hi_m: float) -> list[Boxes]:
    """A signal pole with its head at each corner of every intersection, facing the approaching main traffic."""
    poles, heads = [], []
    for xc in (x for x in street.intersections_x_m if x_lo_m <= x <= x_hi_m):
        for dx in (-1.0, 1.0):
            for side in (1, -1):
                x = xc + dx * (street.cross_half_width_m + street.crosswalk_width_m + 0.5)
                y = street.kerb_y_m(side) + side * KERB_INSET_M
                poles.append([x, y, cfg.signal_pole_height_m / 2])
                heads.append([x, y, cfg.signal_pole_height_m + SIGNAL_HEAD_WLH_M[2] / 2])
    n = len(poles)
    return [_boxes("signal_pole", "static.pole", poles, np.tile((POLE_WIDTH_M, POLE_WIDTH_M, cfg.signal_pole_height_m),
                                                                (n, 1)), np.zeros(n), POLE_RGB, cfg.pole_rcs_dbsm),
            _boxes("signal", "static.sign", heads, np.tile(SIGNAL_HEAD_WLH_M, (n, 1)), np.zeros(n),
                   SIGNAL_RGB, cfg.signal_rcs_dbsm)]


def _kerb_ranges(street: Street, x_lo_m: float, x_hi_m: float) -> list[tuple[float, float]]:
    """x ranges of the main street's kerbs in [x_lo, x_hi]: everywhere except across the cross streets' mouths."""
    ranges, x = [], x_lo_m
    for xc in street.intersections_x_m:
        if xc - street.cross_half_width_m > x:
            ranges.append((x, min(xc - street.cross_half_width_m, x_hi_m)))
        x = max(x, xc + street.cross_half_width_m)
    if x < x_hi_m:
        ranges.append((x, x_hi_m))
    return [(a, b) for a, b in ranges if b - a > 1.0]


def _kerbs(street: Street, cfg: CitySceneryConfig, x_lo_m: float, x_hi_m: float) -> Boxes:
    """Kerb stones along both kerb lines as `kerb_segment_m` boxes, on the sidewalk side of the kerb line."""
    centres, lengths = [], []
    for side in (1, -1):
        y = street.kerb_y_m(side) + side * KERB_WIDTH_M / 2
        for a, b in _kerb_ranges(street, x_lo_m, x_hi_m):
            edges = np.linspace(a, b, max(int(np.ceil((b - a) / cfg.kerb_segment_m)), 1) + 1)
            centres += [[(u + v) / 2, y, KERB_HEIGHT_M / 2] for u, v in zip(edges[:-1], edges[1:])]
            lengths += list(np.diff(edges) - KERB_JOINT_M)
    n = len(centres)
    sizes = np.column_stack([np.full(n, KERB_WIDTH_M), lengths, np.full(n, KERB_HEIGHT_M)]) if n else np.zeros((0, 3))
    return _boxes("kerb", "static.kerb", centres, sizes, np.zeros(n), KERB_RGB, cfg.kerb_rcs_dbsm)


def _posts_along(stretches, spacing_m: float, inset_m: float, size_wlh, street: Street, rng, prefix: str,
                 category: str, rgb, rcs: float) -> Boxes:
    """One small upright object every `spacing_m` along each kerb stretch, `inset_m` behind the kerb."""
    spots = _along(stretches, spacing_m, rng)
    h = size_wlh[2]
    centres = [[x, street.kerb_y_m(s) + s * inset_m, h / 2] for s, x in spots]
    return _boxes(prefix, category, centres, np.tile(size_wlh, (len(spots), 1)), np.zeros(len(spots)), rgb, rcs)


def _corners(street: Street, cfg: CitySceneryConfig, x_lo_m: float, x_hi_m: float) -> list[Boxes]:
    """At every street corner beyond the crosswalk: a guard railing along the kerb, then a row of bollards."""
    railings, bollards = [], []
    start = street.cross_half_width_m + street.crosswalk_width_m + 1.5  # past the signal pole
    for xc in (x for x in street.intersections_x_m if x_lo_m <= x <= x_hi_m):
        for dx in (-1.0, 1.0):
            for side in (1, -1):
                y = street.kerb_y_m(side) + side * FURNITURE_INSET_M
                if cfg.railing_length_m > 0:
                    railings.append([xc + dx * (start + cfg.railing_length_m / 2), y, RAILING_HEIGHT_M / 2])
                first = start + cfg.railing_length_m + 1.0
                bollards += [[xc + dx * (first + i * BOLLARD_PITCH_M), y, BOLLARD_WLH_M[2] / 2]
                             for i in range(cfg.bollards_per_corner)]
    n_r, n_b = len(railings), len(bollards)
    return [_boxes("railing", "static.railing", railings,
                   np.tile((RAILING_WIDTH_M, cfg.railing_length_m, RAILING_HEIGHT_M), (n_r, 1)), np.zeros(n_r),
                   RAILING_RGB, cfg.railing_rcs_dbsm),
            _boxes("bollard", "static.bollard", bollards, np.tile(BOLLARD_WLH_M, (n_b, 1)), np.zeros(n_b),
                   BOLLARD_RGB, cfg.bollard_rcs_dbsm)]


def _furniture(street: Street, cfg: CitySceneryConfig, stretches, rng: np.random.Generator, x_lo_m: float,
               x_hi_m: float) -> list[Boxes]:
    """Kerb stones, street trees, bins, hydrants, and railings and bollards at the corners."""
    w, h = TREE_TRUNK_WH_M
    return [_kerbs(street, cfg, x_lo_m, x_hi_m),
            _posts_along(stretches, cfg.tree_spacing_m, TREE_INSET_M, (w, w, h), street, rng, "tree", "static.tree",
                         TREE_RGB, cfg.tree_rcs_dbsm),
            _posts_along(stretches, cfg.bin_spacing_m, FURNITURE_INSET_M, BIN_WLH_M, street, rng, "bin", "static.bin",
                         BIN_RGB, cfg.bin_rcs_dbsm),
            _posts_along(stretches, cfg.hydrant_spacing_m, FURNITURE_INSET_M, HYDRANT_WLH_M, street, rng, "hydrant",
                         "static.hydrant", HYDRANT_RGB, cfg.hydrant_rcs_dbsm),
            *_corners(street, cfg, x_lo_m, x_hi_m)]


def city_scenery(street: Street, cfg: CitySceneryConfig, stretches: tuple[KerbStretch, ...],
                 rng: np.random.Generator, x_lo_m: float, x_hi_m: float) -> tuple[Boxes, tuple[np.ndarray, ...]]:
    """All static city boxes in [x_lo, x_hi] (ids unique per kind) and the building facade lines (global frame)."""
    buildings, walls = _buildings(street, cfg, rng, x_lo_m, x_hi_m)
    return Boxes.concatenate([buildings, *_kerbside(street, cfg, stretches, rng),
                              *_signals(street, cfg, x_lo_m, x_hi_m),
                              *_furniture(street, cfg, stretches, rng, x_lo_m, x_hi_m)]), walls
