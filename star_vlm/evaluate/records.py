"""Read STAR-Bench QA records (docs/QA_FORMAT.md) and prediction files, with errors naming the file, line and field.

No torch here: `star-vlm score` and the baselines read these without a model.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Sequence

from star_vlm.errors import StarVLMError
from star_vlm.jsonio import read_json, write_jsonl
from star_vlm.qa.schema import IMAGE_PLACEHOLDER, SOURCES, TASKS, QARecord

__all__ = ["IMAGE_PLACEHOLDER", "SOURCES", "TASKS", "QARecord", "read_qa", "read_qa_files", "read_predictions",
           "write_predictions", "read_truth", "select_split"]


def _fail(path: Path, line_no: int, msg: str) -> StarVLMError:
    return StarVLMError(f"{path}:{line_no}: {msg}")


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
    records = [QARecord.from_json(obj, path, n) for n, obj in _read_jsonl(path)]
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
    data = read_json(path, "truth file")
    if not isinstance(data, dict):
        raise StarVLMError(f"{path}: expected a JSON object {{id: true value}}")
    return data


def select_split(records: Sequence[QARecord], split: str, source: str) -> list[QARecord]:
    """Records of `split` ('all' keeps every split) and of `source` ('all' keeps every source)."""
    keep = [r for r in records if split in ("all", r.split) and source in ("all", r.source)]
    if not keep:
        raise StarVLMError(f"no QA records in split {split!r} and source {source!r}")
    return keep
