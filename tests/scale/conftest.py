"""Fixtures of the sharding tests: the config of a tiny multi-scene run and its one-process reference output."""
from __future__ import annotations

from pathlib import Path

import pytest
from scale_runs import SCENES, SECONDS, SEED

from simradar.config import DEFAULT_CONFIG, load_sim_config


@pytest.fixture(scope="module")
def config():
    return load_sim_config(DEFAULT_CONFIG, [f"scenes={SCENES}", f"scene_seconds={SECONDS}", f"seed={SEED}"])


@pytest.fixture(scope="module")
def serial_run(config, tmp_path_factory) -> Path:
    """The reference: one process, scenes in order."""
    from simradar.generate import generate

    root = tmp_path_factory.mktemp("serial") / "sim"
    generate(config, root, show_progress=False)
    return root
