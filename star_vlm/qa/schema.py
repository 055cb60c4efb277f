"""The one QA record type of docs/QA_FORMAT.md, written by `star-vlm bench` and read by train / eval / score.

In memory, `images` and `clean_image` are absolute paths; on disk they are relative to the JSONL file's directory
and the question / answer pair is stored as `messages` (the form TRL, LLaMA-Factory and ms-swift read).
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from star_vlm.errors import StarVLMError

TASKS = ("motion", "radial_velocity", "ego_velocity")
SOURCES = ("radar", "anno", "ego")
IMAGE_PLACEHOLDER = "<image>"
REQUIRED_FIELDS = ("id", "task", "source", "split", "label", "messages", "images", "pixel", "distance_m")


@dataclass(frozen=True)
class QARecord:
    """One question-answer pair; `label` is the radar / anno / ego label ('moving' / 'static' or m/s)."""

    id: str
    task: str
    source: str
    split: str
    label: str | float
    question: str  # user text with one `<image>` placeholder per frame
    answer: str  # assistant text (the training target)
    images: tuple[str, ...]  # absolute paths, oldest frame first; the last is the (marked) keyframe
    pixel: tuple[int, int] | None  # queried pixel (x, y) at the working resolution
    distance_m: float | None  # range from the camera (anno) or radar (radar records), m
    scene_token: str = ""
    sample_token: str = ""
    camera_token: str = ""
    radar_token: str = ""
    point_index: int = -1  # row in the radar pcd (radar records)
    instance_token: str = ""
    scene_name: str = ""
    focal_scale: float | None = None  # working-resolution pixels per original pixel
    intrinsic_px: tuple[float, float, float, float] | None = None  # fx, fy, cx, cy at the working resolution
    frame_timestamps_us: tuple[int, ...] = ()  # one per image
    clean_image: str = ""  # absolute path of the unmarked keyframe ('' if the file does not say)

    @property
    def messages(self) -> list[dict[str, str]]:
        return [{"role": "user", "content": self.question}, {"role": "assistant", "content": self.answer}]

    def to_json(self, base_dir: str | Path) -> str:
        """One JSONL line, image paths relative to `base_dir` (the directory of the JSONL file)."""
        def rel(path: str) -> str:
            return os.path.relpath(path, base_dir)

        data: dict[str, Any] = {
            "id": self.id, "task": self.task, "source": self.source, "split": self.split, "label": self.label,
            "messages": self.messages, "images": [rel(p) for p in self.images],
            "pixel": list(self.pixel) if self.pixel is not None else None, "distance_m": self.distance_m,
            "scene_token": self.scene_token, "scene_name": self.scene_name, "sample_token": self.sample_token,
            "camera_token": self.camera_token, "radar_token": self.radar_token, "point_index": self.point_index,
            "instance_token": self.instance_token, "focal_scale": self.focal_scale,
            "intrinsic_px": list(self.intrinsic_px) if self.intrinsic_px is not None else None,
            "frame_timestamps_us": list(self.frame_timestamps_us),
            "clean_image": rel(self.clean_image) if self.clean_image else "",
        }
        return json.dumps(data, sort_keys=True, ensure_ascii=False)

    @staticmethod
    def from_json(obj: Any, path: Path, line_no: int) -> "QARecord":
        """Validate one parsed JSONL object of file `path`; StarVLMError naming the file, line and field."""
        def fail(msg: str) -> StarVLMError:
            return StarVLMError(f"{path}:{line_no}: {msg}")

        if not isinstance(obj, dict):
            raise fail(f"expected a JSON object, got {type(obj).__name__}")
        missing = [k for k in REQUIRED_FIELDS if k not in obj]
        if missing:
            raise fail(f"missing field(s) {', '.join(missing)}")
        task, source, label = obj["task"], obj["source"], obj["label"]
        if task not in TASKS:
            raise fail(f"field 'task' is {task!r}; valid: {', '.join(TASKS)}")
        if source not in SOURCES:
            raise fail(f"field 'source' is {source!r}; valid: {', '.join(SOURCES)}")
        if task == "motion" and label not in ("moving", "static"):
            raise fail(f"field 'label' is {label!r}; a motion label is 'moving' or 'static'")
        if task != "motion" and (isinstance(label, bool) or not isinstance(label, (int, float))):
            raise fail(f"field 'label' is {label!r}; a velocity label is a number (m/s)")
        messages = obj["messages"]
        roles = [m.get("role") if isinstance(m, dict) else None for m in messages] if isinstance(messages, list) else None
        if roles != ["user", "assistant"] or not all(isinstance(m.get("content"), str) for m in messages):
            raise fail("field 'messages' must be [user, assistant] messages with string content")
        images = obj["images"]
        if not isinstance(images, list) or not images or not all(isinstance(p, str) for p in images):
            raise fail("field 'images' must be a non-empty list of paths")
        question = messages[0]["content"]
        if question.count(IMAGE_PLACEHOLDER) != len(images):
            raise fail(f"field 'messages': {question.count(IMAGE_PLACEHOLDER)} '<image>' placeholders for "
                       f"{len(images)} images")
        base = path.parent
        pixel, distance = obj["pixel"], obj["distance_m"]
        return QARecord(
            id=str(obj["id"]), task=task, source=source, split=str(obj["split"]),
            label=label if task == "motion" else float(label), question=question, answer=messages[1]["content"],
            images=tuple(str((base / p).resolve()) for p in images),
            pixel=None if pixel is None else (int(pixel[0]), int(pixel[1])),
            distance_m=None if distance is None else float(distance),
            scene_token=str(obj.get("scene_token", "")), sample_token=str(obj.get("sample_token", "")),
            camera_token=str(obj.get("camera_token", "")), radar_token=str(obj.get("radar_token", "")),
            point_index=int(obj.get("point_index", -1)), instance_token=str(obj.get("instance_token", "")),
            scene_name=str(obj.get("scene_name", "")),
            focal_scale=None if obj.get("focal_scale") is None else float(obj["focal_scale"]),
            intrinsic_px=tuple(float(v) for v in obj["intrinsic_px"]) if obj.get("intrinsic_px") else None,
            frame_timestamps_us=tuple(int(t) for t in obj.get("frame_timestamps_us", ())),
            clean_image=str((base / obj["clean_image"]).resolve()) if obj.get("clean_image") else "",
        )
