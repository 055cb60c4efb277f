"""Train / eval splits by scene name.

Real nuScenes (the paper): train = v1.0-trainval minus the 10 mini scenes, eval = the mini scenes (so all of
v1.0-mini is eval). Any other version (v1.0-sim): scenes shuffled with a seed, the first ceil(f * n) are eval,
keeping at least one train scene when there are two or more.
"""
from __future__ import annotations

import math

import numpy as np

from star_vlm.config import SplitSection
from star_vlm.errors import StarVLMError

# The official v1.0-mini scenes (mini_train + mini_val of nuscenes.utils.splits).
MINI_SCENES = frozenset({
    "scene-0061", "scene-0103", "scene-0553", "scene-0655", "scene-0757",
    "scene-0796", "scene-0916", "scene-1077", "scene-1094", "scene-1100",
})
NUSCENES_VERSIONS = ("v1.0-mini", "v1.0-trainval")


def split_mode(version: str, section: SplitSection) -> str:
    if section.mode != "auto":
        return section.mode
    return "nuscenes" if version in NUSCENES_VERSIONS else "by_scene"


def assign_splits(scene_names: list[str], version: str, section: SplitSection = SplitSection()) -> dict[str, str]:
    """{scene name: 'train' | 'eval'}; deterministic for a given seed."""
    names = sorted(set(scene_names))
    mode = split_mode(version, section)
    if mode == "nuscenes":
        return {n: "eval" if n in MINI_SCENES else "train" for n in names}
    if mode != "by_scene":
        raise StarVLMError(f"split.mode '{mode}' unknown; valid: auto, nuscenes, by_scene")
    n_eval = math.ceil(section.eval_fraction * len(names))
    if len(names) >= 2 and section.eval_fraction < 1.0:
        n_eval = min(n_eval, len(names) - 1)
    order = np.random.default_rng(section.seed).permutation(len(names))
    eval_names = {names[i] for i in order[:n_eval]}
    return {n: "eval" if n in eval_names else "train" for n in names}
