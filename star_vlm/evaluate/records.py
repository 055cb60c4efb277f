"""Read STAR-Bench QA records (docs/QA_FORMAT.md) and prediction files, with errors naming the file, line and field.

No torch here: `star-vlm score` and the baselines read these without a model.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from star_vlm.errors import StarVLMError
from star_vlm.jsonio import write_jsonl

TASKS = ("motion", "radial_velocity", "ego_velocity")
SOURCES = ("radar", "anno", "ego")
IMAGE_PLACEHOLDER = "<image>"
_REQUIRED = ("id", "task", "source", "split", "label", "messages", "images", "pixel", "distance_m")


@dataclass(frozen=True)
class QARecord:
    """One question-answer pair; `images` are absolute paths, oldest frame first; `label` is the radar/anno label."""

    id: str
    task: str
    source: str
    split: str
    label: str | float
    question: str  # user text with one `<image>` placeholder per frame
    answer: str  # assistant text (the training target)
    images: tuple[str, ...]
    pixel: tuple[int, int] | None  # queried pixel (x, y) at working resolution
    distance_m: float | None  # range from the camera, m
    scene_token: str = ""
    sample_token: str = ""
    camera_token: str = ""
    radar_token: str = ""
    point_index: int = -1
    instance_token: str = ""
    intrinsic_px: tuple[float, float, float, float] | None = None  # fx, fy, cx, cy at working resolution
    frame_timestamps_us: tuple[int, ...] = ()  # one per image
    clean_image: str = ""  # absolute path of the unmarked keyframe ('' if the file does not say)


def _fail(path: Path, line_no: int, msg: str) -> StarVLMError:
    return StarVLMError(f"{path}:{line_no}: {msg}")


def _parse_record(obj: Any, path: Path, line_no: int) -> QARecord:
    if not isinstance(obj, dict):
        raise _fail(path, line_no, f"expected a JSON object, got {type(obj).__name__}")
    missing = [k for k in _REQUIRED if k not in obj]
    if missing:
        raise _fail(path, line_no, f"missing field(s) {', '.join(missing)}")
    task, source = obj["task"], obj["source"]
    if task not in TASKS:
        raise _fail(path, line_no, f"field 'task' is {task!r}; valid: {', '.join(TASKS)}")
    if source not in SOURCES:
        raise _fail(path, line_no, f"field 'source' is {source!r}; valid: {', '.join(SOURCES)}")
    label = obj["label"]
    if task == "motion" and label not in ("moving", "static"):
        raise _fail(path, line_no, f"field 'label' is {label!r}; a motion label is 'moving' or 'static'")
    if task != "motion" and not isinstance(label, (int, float)):
        raise _fail(path, line_no, f"field 'label' is {label!r}; a velocity label is a number (m/s)")
    messages = obj["messages"]
    roles = [m.get("role") for m in messages] if isinstance(messages, list) else None
    if roles != ["user", "assistant"] or not all(isinstance(m.get("content"), str) for m in messages):
        raise _fail(path, line_no, "field 'messages' must be [user, assistant] messages with string content")
    images = obj["images"]
    if not isinstance(images, list) or not images or not all(isinstance(p, str) for p in images):
        raise _fail(path, line_no, "field 'images' must be a non-empty list of paths")
    question = messages[0]["content"]
    if question.count(IMAGE_PLACEHOLDER) != len(images):
        raise _fail(path, line_no, f"field 'messages': {question.count(IMAGE_PLACEHOLDER)} '<image>' placeholders "
                                   f"for {len(images)} images")
    pixel = obj["pixel"]
    distance = obj["distance_m"]
    return QARecord(
        id=str(obj["id"]), task=task, source=source, split=str(obj["split"]),
        label=label if task == "motion" else float(label),
        question=question, answer=messages[1]["content"],
        images=tuple(str((path.parent / p).resolve()) for p in images),
        pixel=None if pixel is None else (int(pixel[0]), int(pixel[1])),
        distance_m=None if distance is None else float(distance),
        scene_token=str(obj.get("scene_token", "")), sample_token=str(obj.get("sample_token", "")),
        camera_token=str(obj.get("camera_token", "")), radar_token=str(obj.get("radar_token", "")),
        point_index=int(obj.get("point_index", -1)), instance_token=str(obj.get("instance_token", "")),
        intrinsic_px=tuple(float(v) for v in obj["intrinsic_px"]) if obj.get("intrinsic_px") else None,
        frame_timestamps_us=tuple(int(t) for t in obj.get("frame_timestamps_us", ())),
        clean_image=str((path.parent / obj["clean_image"]).resolve()) if obj.get("clean_image") else "",
    )


def _read_jsonl(path: Path) -> list[tuple[int, Any]]:
    if not path.is_file():
        raise StarVLMError(f"{path}: file not found")
    rows = []
    for line_no, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if not line.strip():
            continue
        try:
            rows.append((line_no, json.loads(line)))
        except json.JSONDecodeError as exc:
            raise _fail(path, line_no, f"not valid JSON: {exc.msg}") from None
    return rows


def read_qa(path: str | Path) -> list[QARecord]:
    """All records of one QA JSONL file; StarVLMError on an empty file, a missing field or a duplicate id."""
    path = Path(path)
    records = [_parse_record(obj, path, n) for n, obj in _read_jsonl(path)]
    if not records:
        raise StarVLMError(f"{path}: empty QA file (no records)")
    seen: set[str] = set()
    for r in records:
        if r.id in seen:
            raise StarVLMError(f"{path}: duplicate id {r.id!r}")
        seen.add(r.id)
    return records


def read_qa_files(paths: list[str | Path]) -> list[QARecord]:
    """Records of several QA files, in order; ids must be unique across files."""
    records = [r for p in paths for r in read_qa(p)]
    ids = [r.id for r in records]
    if len(set(ids)) != len(ids):
        raise StarVLMError(f"{', '.join(map(str, paths))}: an id occurs in more than one QA file")
    return records


def read_predictions(path: str | Path) -> dict[str, str]:
    """`{"id", "prediction"}` JSONL -> {id: raw model text}; StarVLMError on a missing field or duplicate id."""
    path = Path(path)
    out: dict[str, str] = {}
    for line_no, obj in _read_jsonl(path):
        if not isinstance(obj, dict) or "id" not in obj or "prediction" not in obj:
            raise _fail(path, line_no, "each line needs fields 'id' and 'prediction'")
        key = str(obj["id"])
        if key in out:
            raise _fail(path, line_no, f"duplicate id {key!r}")
        out[key] = "" if obj["prediction"] is None else str(obj["prediction"])
    return out


def write_predictions(path: str | Path, predictions: dict[str, str]) -> None:
    """Write {id: text} as `{"id", "prediction"}` JSONL, one line per id in the given order."""
    write_jsonl(path, ({"id": k, "prediction": v} for k, v in predictions.items()), sort_keys=False)


def read_truth(path: str | Path) -> dict[str, str | float]:
    """A JSON object {QA id: exact value} ('moving'/'static' or m/s), as written by the audits."""
    path = Path(path)
    if not path.is_file():
        raise StarVLMError(f"{path}: file not found")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise StarVLMError(f"{path}: not valid JSON: {exc.msg}") from None
    if not isinstance(data, dict):
        raise StarVLMError(f"{path}: expected a JSON object {{id: true value}}")
    return data


def select_split(records: Sequence[QARecord], split: str, source: str) -> list[QARecord]:
    """Records of `split` ('all' keeps every split) and of `source` ('all' keeps every source)."""
    keep = [r for r in records if split in ("all", r.split) and source in ("all", r.source)]
    if not keep:
        raise StarVLMError(f"no QA records in split {split!r} and source {source!r}")
    return keep
