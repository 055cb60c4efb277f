"""JSON and files for star_vlm: atomic writers for every output (temp file in the same directory, then os.replace, so an
interrupted run never leaves a half-written file; non-finite floats become null, JSON has no NaN) and one reader
whose errors name the file."""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Iterable

from star_vlm.errors import StarVLMError


def finite_or_none(value: Any) -> Any:
    """`value` with every non-finite float (nested in dicts / lists / tuples) replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(v) for v in value]
    return value


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """Write `data` to `path` through a temp file in the same directory and os.replace."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temp = path.with_name(path.name + ".tmp")
    temp.write_bytes(data)
    os.replace(temp, path)
    return path


def write_text_atomic(path: str | Path, text: str) -> Path:
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_json(path: str | Path, value: Any, indent: int | None = 2, sort_keys: bool = True) -> Path:
    """Write `value` as JSON (non-finite floats as null) atomically."""
    text = json.dumps(finite_or_none(value), indent=indent, sort_keys=sort_keys, allow_nan=False, ensure_ascii=False)
    return write_text_atomic(path, text + "\n")


def write_jsonl(path: str | Path, rows: Iterable[Any], sort_keys: bool = True) -> Path:
    """One JSON object per line, atomically."""
    lines = (json.dumps(finite_or_none(r), sort_keys=sort_keys, allow_nan=False, ensure_ascii=False) for r in rows)
    return write_text_atomic(path, "".join(line + "\n" for line in lines))


def read_json(path: str | Path, what: str) -> Any:
    """Parsed JSON of `path`; StarVLMError naming the file and `what` it should hold if missing or malformed."""
    path = Path(path)
    if not path.is_file():
        raise StarVLMError(f"{path}: {what} not found")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise StarVLMError(f"{path}: {what} is not valid JSON ({exc})") from None
