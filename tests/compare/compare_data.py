"""Tiny simulated datasets for the comparison and calibration tests (imported by name: unique module name)."""
from __future__ import annotations

from pathlib import Path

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
