"""A small synthetic QA set in the STAR-Bench format (docs/QA_FORMAT.md), for tests and benchmarks only.

Each record has K noisy JPEG frames with a bright square at the queried pixel; for 'moving' points and nonzero
velocities the square shifts between frames in proportion to the velocity, so a model can learn from the pixels.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

Q_MOTION = "What is the motion state of the point indicated by the red arrow at pixel ({x}, {y}) relative to the camera?"
Q_RADIAL = ("What is the radial velocity (in m/s) of the point indicated by the red arrow at pixel ({x}, {y}) "
            "relative to the camera?")
Q_EGO = "What is the velocity (in m/s) of the ego vehicle (camera) in the last frame?"


def _frames(rng: np.random.Generator, size: tuple[int, int], x: int, y: int, shift_px: float, k: int) -> list:
    w, h = size
    frames = []
    for i in range(k):
        img = rng.integers(0, 60, (h, w, 3), dtype=np.uint8)
        cx = int(np.clip(x - shift_px * (k - 1 - i), 4, w - 5))
        img[max(0, y - 4):y + 4, max(0, cx - 4):cx + 4] = (230, 40, 40)
        frames.append(img)
    return frames


def write_synthetic_qa(root: str | Path, n: int, seed: int, size: tuple[int, int] = (56, 56), frames: int = 2,
                       split: str = "train") -> Path:
    """Write root/qa.jsonl and root/images/*.jpg with `n` records cycling motion / radial / ego; returns the JSONL."""
    root = Path(root)
    (root / "images").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    w, h = size
    lines = []
    for i in range(n):
        task = ("motion", "radial_velocity", "ego_velocity")[i % 3]
        x, y = int(rng.integers(8, w - 8)), int(rng.integers(8, h - 8))
        if task == "motion":
            label: str | float = "moving" if rng.random() < 0.5 else "static"
            shift, question = (3.0 if label == "moving" else 0.0), Q_MOTION.format(x=x, y=y)
            answer = f"The point has motion state {label}."
        elif task == "radial_velocity":
            label = round(float(rng.uniform(-6, 6)), 2)
            shift, question = label, Q_RADIAL.format(x=x, y=y)
            answer = f"The point has radial velocity {label:.2f} m/s relative to the camera."
        else:
            label = round(float(rng.uniform(0, 12)), 2)
            shift, question = label / 2, Q_EGO
            answer = f"The ego vehicle has velocity {label:.2f} m/s."
        paths = []
        for k, img in enumerate(_frames(rng, size, x, y, shift, frames)):
            rel = f"images/{split}_{i:05d}_{k}.jpg"
            Image.fromarray(img).save(root / rel, quality=90)
            paths.append(rel)
        ego = task == "ego_velocity"
        lines.append({
            "id": f"{split}/{i}/{task}", "task": task, "source": "ego" if ego else ("radar", "anno")[i % 2],
            "split": split, "label": label, "pixel": None if ego else [x, y],
            "distance_m": None if ego else round(float(rng.uniform(2, 60)), 2),
            "messages": [{"role": "user", "content": "<image>" * frames + question},
                         {"role": "assistant", "content": answer}],
            "images": paths, "scene_token": f"scene{i % 4}", "sample_token": f"sample{i}", "camera_token": "",
            "radar_token": "", "point_index": -1, "instance_token": "", "focal_scale": 1.0,
            "clean_image": paths[-1],  # the frames carry no arrow: the keyframe is its own unmarked copy
        })
    path = root / "qa.jsonl"
    path.write_text("".join(json.dumps(line, sort_keys=True) + "\n" for line in lines), encoding="utf-8")
    return path
