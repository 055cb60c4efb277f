"""Shared fixtures. `sim_dataset`: a tiny simradar dataset (1 scene, 2 s, nuScenes CAM_FRONT/RADAR_FRONT geometry)
generated once per test session with the default config; tests must treat it as read-only."""
from __future__ import annotations

from pathlib import Path

import pytest

SIM_DATASET_ARGS = ("--scenes", "1", "--seconds", "2.0", "--seed", "7")


@pytest.fixture(scope="session")
def sim_dataset(tmp_path_factory) -> Path:
    """The dataroot of a generated nuScenes-format dataset (version 'v1.0-sim') with truth/ beside it."""
    from simradar.cli import main
    from simradar.config import DEFAULT_CONFIG

    root = tmp_path_factory.mktemp("sim_dataset") / "dataroot"
    code = main(["generate", "--config", str(DEFAULT_CONFIG), "--out", str(root), "--no-progress", *SIM_DATASET_ARGS])
    assert code == 0, "simradar generate failed for the sim_dataset fixture"
    return root
