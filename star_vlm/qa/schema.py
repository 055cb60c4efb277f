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

from star_vlm.config import MarkerSection
from star_vlm.errors import StarVLMError

TASKS = ("motion", "radial_velocity", "ego_velocity")
SOURCES = ("radar", "anno", "ego")
IMAGE_PLACEHOLDER = "<image>"
REQUIRED_FIELDS = ("id", "task", "source", "split", "label", "messages", "images", "pixel", "distance_m")
MARKER_KEYS = ("length_px", "head_px", "thickness_px", "color_rgb")


def label_text(task: str, label: str | float) -> str:
    """The label as the answer writes it: the motion word, or the velocity with two decimals (no -0.00)."""
    if task == "motion":
        return str(label)
    rounded = round(float(label), 2)
    return f"{0.0 if rounded == 0 else rounded:.2f}"


@dataclass(frozen=True)
class QARecord:
    """One question-answer pair; `label` is the radar / anno / ego label ('moving' / 'static' or m/s).

    On disk `label` is always the answer's string and `label_value` the number (null for motion), so that every
    column has one type; in memory `label` is the word or the float."""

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
    marker: MarkerSection | None = None  # the arrow of images[-1], drawn on clean_image at pixel (None: unmarked)

    @property
    def messages(self) -> list[dict[str, str]]:
        return [{"role": "user", "content": self.question}, {"role": "assistant", "content": self.answer}]

    def to_json(self, base_dir: str | Path) -> str:
        """One JSONL line, image paths relative to `base_dir` (the directory of the JSONL file)."""
        prefix = os.path.join(os.path.abspath(base_dir), "")

        def rel(path: str) -> str:  # the bench's own paths lie under base_dir: no relpath walk per path
            return path[len(prefix):] if path.startswith(prefix) and ".." not in path else os.path.relpath(path, base_dir)

        data: dict[str, Any] = {
            "id": self.id, "task": self.task, "source": self.source, "split": self.split,
            "label": label_text(self.task, self.label),
            "label_value": None if self.task == "motion" else float(self.label),
            "messages": self.messages, "images": [rel(p) for p in self.images],
            "pixel": list(self.pixel) if self.pixel is not None else None, "distance_m": self.distance_m,
            "scene_token": self.scene_token, "scene_name": self.scene_name, "sample_token": self.sample_token,
            "camera_token": self.camera_token, "radar_token": self.radar_token, "point_index": self.point_index,
            "instance_token": self.instance_token, "focal_scale": self.focal_scale,
            "intrinsic_px": list(self.intrinsic_px) if self.intrinsic_px is not None else None,
            "frame_timestamps_us": list(self.frame_timestamps_us),
            "clean_image": rel(self.clean_image) if self.clean_image else "",
            "marker": None if self.marker is None else self.marker.model_dump(mode="json"),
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
        if task != "motion":
            label = _velocity_label(obj, fail)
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
            label=label, question=question, answer=messages[1]["content"],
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
            marker=_marker(obj.get("marker"), fail),
        )


def _velocity_label(obj: dict, fail) -> float:
    """m/s of a velocity record: `label_value` (with `label` its two-decimal string), or a numeric `label` (files
    written before `label_value` existed)."""
    label, value = obj["label"], obj.get("label_value")
    if value is None:
        if isinstance(label, bool) or not isinstance(label, (int, float)):
            raise fail(f"field 'label_value' is missing or null; a velocity record needs it (m/s), got label {label!r}")
        return float(label)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise fail(f"field 'label_value' is {value!r}; a velocity label is a number (m/s)")
    if isinstance(label, str) and label != label_text("radial_velocity", value):
        raise fail(f"field 'label' is {label!r} but 'label_value' is {value!r}; label must be the two-decimal string")
    return float(value)


def _marker(value: Any, fail) -> MarkerSection | None:
    if value is None:
        return None
    if not isinstance(value, dict) or set(value) != set(MARKER_KEYS):
        raise fail(f"field 'marker' must be null or an object with keys {', '.join(MARKER_KEYS)}")
    try:
        return MarkerSection.model_validate(value)
    except ValueError as exc:
        raise fail(f"field 'marker': {str(exc).splitlines()[0]}") from None
