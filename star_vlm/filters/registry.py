"""The radar occlusion filters by name: `FILTERS` (name -> `Filter`), `get_filter` (fails loudly, listing the valid
names) and `apply_filter` (the configured filter on a `FilterInputs`). The names equal `config.FILTER_NAMES` less
the alias `off` (= `none`)."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from star_vlm.config import FilterSection
from star_vlm.errors import StarVLMError
from star_vlm.filters.boxes import boxes_keep
from star_vlm.filters.combined import combined_keep
from star_vlm.filters.doppler import doppler_keep
from star_vlm.filters.inputs import FilterInputs
from star_vlm.filters.lidar_rules import lidar_depth_keep, lidar_neighbours_keep
from star_vlm.filters.lidar_surface import lidar_surface_keep
from star_vlm.filters.neighbours import occlusion_keep_mask_batch

ALIASES = {"off": "none"}


@dataclass(frozen=True)
class Filter:
    """One registered filter: keep(inputs, params) -> (N,) bool; its params are `FilterSection.<name>` (or None)."""

    name: str
    keep: Callable[[FilterInputs, object], np.ndarray]
    needs_lidar: bool
    summary: str


def _paper(inputs: FilterInputs, p) -> np.ndarray:
    return occlusion_keep_mask_batch(inputs.uv_px, inputs.depth_m, inputs.keyframe, p.radius_px, p.depth_margin_m,
                                     "nearest")


def _any(inputs: FilterInputs, p) -> np.ndarray:
    return occlusion_keep_mask_batch(inputs.uv_px, inputs.depth_m, inputs.keyframe, p.radius_px, p.depth_margin_m,
                                     "any")


def _none(inputs: FilterInputs, _p) -> np.ndarray:
    return np.ones(len(inputs), dtype=bool)


FILTERS: dict[str, Filter] = {f.name: f for f in (
    Filter("paper", _paper, False, "nearest radar neighbour within N px closer by tau occludes (STAR-Bench)"),
    Filter("any", _any, False, "any radar neighbour within N px closer by tau occludes"),
    Filter("none", _none, False, "keep every projected point"),
    Filter("lidar_neighbours", lidar_neighbours_keep, True, "3 nearest lidar points must agree in depth (Lin et al.)"),
    Filter("lidar_depth", lidar_depth_keep, True, "z-test against accumulated lidar depth around the pixel"),
    Filter("boxes", boxes_keep, False, "camera ray enters a nearer (or enclosing) annotated box"),
    Filter("doppler", doppler_keep, False, "compensated radial velocity matches neither static nor its box"),
    Filter("combined", combined_keep, False, "boxes AND doppler AND lidar_depth where lidar exists"),
    Filter("lidar_surface", lidar_surface_keep, True, "a surface at the point (lidar or box), enough of it seen "
           "by the camera over lidar and box occluders, strict doppler, boxes"),
)}


def get_filter(name: str) -> Filter:
    """The registered filter `name` (or its alias), else StarVLMError listing every valid name."""
    key = ALIASES.get(name, name)
    if key not in FILTERS:
        valid = ", ".join(sorted(FILTERS) + sorted(ALIASES))
        raise StarVLMError(f"radar filter '{name}' unknown; valid: {valid}")
    return FILTERS[key]


def filter_params(section: FilterSection, name: str):
    """The parameter section of filter `name` in the config (None for a filter without parameters)."""
    return getattr(section, get_filter(name).name, None)


def apply_filter(section: FilterSection, inputs: FilterInputs, name: str | None = None) -> np.ndarray:
    """(N,) bool keep mask of filter `name` (default: the configured `section.name`) with its configured params."""
    name = section.name if name is None else name
    return get_filter(name).keep(inputs, filter_params(section, name))
