"""Two tiny simulated datasets that differ only in the radar velocity noise (same seed: common random numbers)."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare_data import SIGMA_REAL_MPS, SIGMA_SIM_MPS, generate_tiny  # noqa: E402


@pytest.fixture(scope="session")
def noise_pair(tmp_path_factory) -> tuple[Path, Path]:
    base = tmp_path_factory.mktemp("noise_pair")
    return (generate_tiny(base / "sim", SIGMA_SIM_MPS), generate_tiny(base / "real", SIGMA_REAL_MPS))


@pytest.fixture(scope="session")
def compare_out(noise_pair, tmp_path_factory) -> Path:
    from star_vlm.cli import main

    out = tmp_path_factory.mktemp("compare") / "out"
    sim, real = noise_pair
    assert main(["compare", "--sim", str(sim), "--real", str(real), "--real-version", "v1.0-sim", "--out", str(out),
                 "--no-progress"]) == 0
    return out
