"""Colours: palette, sun and Lambert shading, haze and per-frame light randomisation.

Backgrounds (sky, off-road ground, asphalt, markings) are shaded once per camera (background.py) from these colours;
per frame the sun direction, each box's paint and the exposure of the whole frame vary.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simradar.camera.config import RenderConfig
from simradar.camera.faces import BODY, HEAD_LIGHT, LOWER, N_CODES, TAIL_LIGHT, WHEEL, WINDOW, VisibleFaces

# Base colours, RGB in 0..255 (before light, exposure and haze).
SKY_ZENITH = np.array([78.0, 128.0, 198.0])
SKY_HORIZON = np.array([198.0, 211.0, 224.0])  # also the haze colour that far surfaces fade into
GROUND_ALBEDO = np.array([104.0, 122.0, 72.0])  # off-road grass and soil
ASPHALT_ALBEDO = np.array([96.0, 96.0, 100.0])
MARKING_ALBEDO = np.array([236.0, 236.0, 228.0])
DETAIL_ALBEDO = {WINDOW: (40.0, 50.0, 62.0), LOWER: (38.0, 38.0, 40.0), WHEEL: (20.0, 20.0, 22.0)}
LIGHT_COLOUR = {TAIL_LIGHT: (200.0, 28.0, 26.0), HEAD_LIGHT: (238.0, 234.0, 212.0)}  # lamps: not shaded
SKY_GRADIENT_RAD = 0.6  # elevation above the horizon at which the sky reaches its zenith colour


def sun_direction(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """(3,) unit vector towards the sun, global frame (azimuth counter-clockwise from +x)."""
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


def lambert(normal_global: np.ndarray, sun_global: np.ndarray, ambient: float) -> np.ndarray:
    """(F,) brightness of surfaces with (F, 3) unit normals: ambient + (1 - ambient) max(0, n . sun)."""
    return ambient + (1.0 - ambient) * np.maximum(np.asarray(normal_global) @ sun_global, 0.0)


def haze_fraction(distance_m: np.ndarray, render: RenderConfig) -> np.ndarray:
    """Share of the haze colour in a surface seen from `distance_m`."""
    return 1.0 - np.exp(-np.asarray(distance_m, dtype=float) / render.haze_distance_m)


@dataclass(frozen=True)
class FrameLight:
    """Per-frame lighting and colour randomisation."""

    sun_global: np.ndarray  # (3,) unit vector towards the sun, global frame
    exposure: float  # gain of the whole frame
    paint_gain: np.ndarray  # (N, 3) RGB gains of each box's paint (1 for scenery)


def draw_light(render: RenderConfig, is_vehicle: np.ndarray, rng: np.random.Generator) -> FrameLight:
    """Draw this frame's light for boxes with (N,) `is_vehicle`; scenery keeps its paint (gain 1) so that a
    guardrail stays one colour. Always the same number of draws for the same number of boxes."""
    jitter = render.sun_jitter_deg * rng.standard_normal(2)
    sun = sun_direction(render.sun_azimuth_deg + jitter[0], np.clip(render.sun_elevation_deg + jitter[1], 1.0, 90.0))
    exposure = float(np.clip(1.0 + render.exposure_jitter * rng.standard_normal(), 0.5, 1.5))
    paint_jitter = render.colour_jitter * rng.standard_normal((len(is_vehicle), 3)) * np.asarray(is_vehicle)[:, None]
    paint_gain = np.clip(1.0 + paint_jitter, 0.5, 1.5)
    return FrameLight(sun, exposure, paint_gain)


def face_colours(
    faces: VisibleFaces, paint_rgb: np.ndarray, light: FrameLight, render: RenderConfig, index: np.ndarray | None = None
) -> np.ndarray:
    """(F, N_CODES, 3) uint8 RGB of each colour code on each face: shaded, then faded into the haze by distance.

    `paint_rgb` (N, 3) is the base colour of the boxes the faces index; `index` picks the faces to colour (all
    when None), and the result has one row per picked face.
    """
    index = np.arange(len(faces)) if index is None else np.asarray(index, dtype=int)
    box = faces.box_index[index]
    lit = lambert(faces.normal_global[index], light.sun_global, render.ambient)[:, None]  # (F, 1)
    out = np.zeros((len(index), N_CODES, 3))
    out[:, BODY] = np.asarray(paint_rgb, dtype=float)[box] * light.paint_gain[box] * lit
    for code, albedo in DETAIL_ALBEDO.items():
        out[:, code] = np.asarray(albedo) * lit
    for code, colour in LIGHT_COLOUR.items():
        out[:, code] = colour
    f = haze_fraction(faces.center_depth_m[index], render)[:, None, None]
    return np.clip(np.round((1 - f) * out + f * SKY_HORIZON), 0, 255).astype(np.uint8)
