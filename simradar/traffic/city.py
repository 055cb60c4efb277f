"""Kerbside city scenery of the urban street: building fronts, street lights, signs, signal poles, Jersey barriers.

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


def city_scenery(street: Street, cfg: CitySceneryConfig, stretches: tuple[KerbStretch, ...],
                 rng: np.random.Generator, x_lo_m: float, x_hi_m: float) -> tuple[Boxes, tuple[np.ndarray, ...]]:
    """All static city boxes in [x_lo, x_hi] (ids unique per kind) and the building facade lines (global frame)."""
    buildings, walls = _buildings(street, cfg, rng, x_lo_m, x_hi_m)
    return Boxes.concatenate([buildings, *_kerbside(street, cfg, stretches, rng),
                              *_signals(street, cfg, x_lo_m, x_hi_m)]), walls
