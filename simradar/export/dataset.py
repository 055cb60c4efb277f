"""The dataset as a whole: the run manifest, per-scene fragments (resume state) and the final assembly of the 13
tables and the dataset-wide truth files from all fragments. Every write is atomic.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from simradar import SCHEMA_VERSION, __version__
from simradar.errors import SimulationInputError
from simradar.export import layout
from simradar.export.files import encode_png, json_bytes, write_bytes_atomic, write_json_atomic
from simradar.export.schema import TABLE_NAMES, attribute_rows, category_rows, check_rows, make_token, visibility_rows
from simradar.export.tables import calibrated_sensor_rows, sensor_rows


class DatasetStateError(SimulationInputError):
    """The output folder holds a run that cannot be resumed with this config (or is not a simradar dataset)."""


def manifest(config: Any, complete: bool) -> dict:
    """What the dataset records about itself: resolved config, seed, package and schema versions."""
    return {
        "generator": "simradar",
        "package_version": __version__,
        "schema_version": SCHEMA_VERSION,
        "nuscenes_version": config.export.version,
        "seed": config.seed,
        "config": config.model_dump(mode="json"),
        "complete": bool(complete),
    }


def check_resumable(root: Path, config: Any) -> None:
    """Raise DatasetStateError unless `root`'s manifest was written by the same config, seed and versions."""
    path = root / layout.manifest_path()
    if not path.is_file():
        raise DatasetStateError(f"{root}: no {layout.manifest_path()}; not a simradar run that can be resumed")
    recorded = json.loads(path.read_text())
    wanted = manifest(config, complete=False)
    for key in ("package_version", "schema_version", "seed", "config"):
        if recorded.get(key) != json.loads(json_bytes(wanted[key])):  # as written: floats rounded
            raise DatasetStateError(f"{path}: '{key}' differs from this run's; use --overwrite to start again")


def map_token(seed: int, location: str) -> str:
    return make_token(seed, "map", location)


@dataclass
class InstanceRegistry:
    """truth/instances.json: ids (vehicle instance tokens, 'scenery/...') with 1-based indices for instance maps."""

    ids: list[str] = field(default_factory=list)
    _index: dict[str, int] = field(default_factory=dict)

    def extend(self, ids: list[str]) -> None:
        for body in ids:
            self.index_of(body)

    def index_of(self, body_id: str) -> int:
        """1-based index of `body_id`, added at the end if new."""
        if body_id not in self._index:
            if len(self.ids) >= np.iinfo(np.uint16).max:
                raise SimulationInputError("more than 65535 instances (vehicles and scenery over all scenes): the "
                                           "uint16 instance maps cannot index them; generate fewer scenes per dataset")
            self.ids.append(body_id)
            self._index[body_id] = len(self.ids)
        return self._index[body_id]

    @property
    def mapping(self) -> Mapping[str, int]:
        """Read-only id -> 1-based index view (what `simradar.camera.render_frame` takes as `instance_index`)."""
        return MappingProxyType(self._index)


class SceneInstances:
    """One scene's view of the dataset's InstanceRegistry, what a SceneWriter takes as its registry.

    `ids` lists the bodies this scene has met, in first-seen order, whatever earlier scenes registered: that list
    (the scene fragment's "instances") depends on the scene alone, so scenes can be simulated in any order or on
    any machine, and extending a registry with the fragments in scene order always gives the same dataset-wide
    indices. `SceneInstances.fixed(index)` (sharded runs: the indices were worked out beforehand from every
    scene's traffic) makes a body missing from `index` an error instead of a new entry.
    """

    def __init__(self, registry: InstanceRegistry):
        self._registry: InstanceRegistry | None = registry
        self._fixed: Mapping[str, int] | None = None
        self.ids: list[str] = []
        self._seen: set[str] = set()

    @classmethod
    def fixed(cls, index: Mapping[str, int]) -> "SceneInstances":
        view = cls(InstanceRegistry())
        view._registry, view._fixed = None, MappingProxyType(dict(index))
        return view

    def index_of(self, body_id: str) -> int:
        if self._fixed is None:
            index = self._registry.index_of(body_id)
        elif body_id in self._fixed:
            index = self._fixed[body_id]
        else:
            raise RuntimeError(f"instance {body_id!r} has no prepared index: the traffic differs between the two "
                               "passes of a sharded run")
        if body_id not in self._seen:
            self._seen.add(body_id)
            self.ids.append(body_id)
        return index

    @property
    def mapping(self) -> Mapping[str, int]:
        return self._fixed if self._fixed is not None else self._registry.mapping


def read_fragment(root: Path, scene_index: int) -> dict | None:
    """A finished scene's fragment, or None if that scene has not finished."""
    path = root / layout.fragment_path(scene_index)
    return json.loads(path.read_text()) if path.is_file() else None


def assemble(root: Path, config: Any, n_scenes: int) -> None:
    """Write the 13 tables, instances.json, ego_motion.json and annotation_motion.json from all scene fragments."""
    export, rig = config.export, config.rig
    fragments = [read_fragment(root, i) for i in range(n_scenes)]
    missing = [i for i, f in enumerate(fragments) if f is None]
    if missing:
        raise DatasetStateError(f"{root}: scenes {missing} have no fragment; the run is unfinished")
    tables: dict[str, list[dict]] = {name: [] for name in TABLE_NAMES}
    tables["category"] = category_rows()
    tables["attribute"] = attribute_rows()
    tables["visibility"] = visibility_rows()
    tables["sensor"] = sensor_rows(rig.camera, rig.radar, rig.lidar)
    tables["calibrated_sensor"] = calibrated_sensor_rows(config.seed, rig.camera, rig.radar, rig.lidar)
    registry = InstanceRegistry()
    ego_motion, annotation_motion = [], []
    for fragment in fragments:
        for name, rows in fragment["tables"].items():
            tables[name].extend(rows)
        registry.extend(fragment["instances"])
        ego_motion.extend(fragment["ego_motion"])
        annotation_motion.extend(fragment["annotation_motion"])
    token = map_token(config.seed, export.location)
    tables["map"] = [
        {
            "token": token,
            "log_tokens": [row["token"] for row in tables["log"]],
            "category": export.map_category,
            "filename": layout.map_path(token),
        }
    ]
    write_bytes_atomic(root / layout.map_path(token), encode_png(np.zeros((export.map_size_px,) * 2, np.uint8)))
    for name in TABLE_NAMES:
        check_rows(name, tables[name])
        write_json_atomic(root / layout.table_path(export.version, name), tables[name])
    write_json_atomic(root / layout.instances_path(), registry.ids)
    write_json_atomic(root / layout.ego_motion_path(export.version), ego_motion)
    write_json_atomic(root / layout.annotation_motion_path(export.version), annotation_motion)
    write_json_atomic(root / layout.manifest_path(), manifest(config, complete=True))


def merge(root: Path) -> int:
    """Assemble `root` from its fragments with the config its manifest recorded (`simradar merge`): for runs whose
    scenes were written on several machines into per-node folders and then copied together. Returns the scene
    count; DatasetStateError if the manifest is missing or a scene has no fragment."""
    from simradar.config import SimConfig

    root = Path(root)
    path = root / layout.manifest_path()
    if not path.is_file():
        raise DatasetStateError(f"{root}: no {layout.manifest_path()}; not a simradar run to merge")
    recorded = json.loads(path.read_text())
    if recorded.get("package_version") != __version__ or recorded.get("schema_version") != SCHEMA_VERSION:
        raise DatasetStateError(f"{path}: written by simradar {recorded.get('package_version')} (schema "
                                f"{recorded.get('schema_version')}); this is {__version__} (schema {SCHEMA_VERSION})")
    config = SimConfig.model_validate(recorded["config"])
    assemble(root, config, config.scenes)
    return config.scenes
