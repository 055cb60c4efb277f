"""Two tiny simulated datasets that differ only in the radar velocity noise (same seed: common random numbers)."""
from __future__ import annotations

from pathlib import Path

import pytest

SIGMA_SIM_MPS, SIGMA_REAL_MPS = 0.15, 0.30  # well above the 0.25 m/s quantisation's 0.07 m/s rms
FAST_EXPORT = ("export.camera_frames=keyframes_and_previous", "export.frames_before_keyframe=4")


def generate_tiny(root: Path, velocity_noise_mps: float, seed: int = 7, seconds: float = 2.0,
                  extra: tuple[str, ...] = ()) -> Path:
    from simradar.cli import main

    args = ["generate", "--out", str(root), "--scenes", "1", "--seconds", str(seconds), "--seed", str(seed),
            "--no-progress", "--set", f"rig.radar.velocity_noise_mps={velocity_noise_mps}"]
    for item in (*FAST_EXPORT, *extra):
        args += ["--set", item]
    assert main(args) == 0
    return root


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
