"""TADBench scoring: Exact VQA over the eight motion phrases and MCQ by the first valid option letter.

Records (`question`, `options`, `answer`, `scene_token`, `sample_token`, optional `id`) come from a JSON list or a
JSONL file. A record with options is an MCQ item (answer = option letter), one without is an Exact VQA item
(answer = one of MOTION_PHRASES). A missing or unmatched answer counts as wrong.
"""
from __future__ import annotations

import json
import re
import string
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from star_vlm.errors import StarVLMError

MOTION_PHRASES = ("Starting", "Stopping", "Turn left", "Turn right", "Change lane to the left",
                  "Change lane to the right", "Straight, constant speed", "Stopped")
_PUNCT = str.maketrans("", "", string.punctuation)
_REQUIRED = ("question", "options", "answer", "scene_token", "sample_token")


def normalise(text: str) -> str:
    """Lowercase, strip, remove ASCII punctuation, collapse whitespace."""
    return " ".join(text.lower().translate(_PUNCT).split())


_PHRASE_BY_NORM = {normalise(p): p for p in MOTION_PHRASES}


@dataclass(frozen=True)
class TADRecord:
    id: str
    question: str
    options: tuple[str, ...]  # option texts in letter order A, B, ...; empty for Exact VQA
    answer: str  # option letter (MCQ) or motion phrase (Exact VQA)
    scene_token: str
    sample_token: str

    @property
    def letters(self) -> tuple[str, ...]:
        return tuple(string.ascii_uppercase[: len(self.options)])


def _options(raw: Any, where: str) -> tuple[str, ...]:
    if raw is None:
        return ()
    if isinstance(raw, dict):  # {"A": "...", "B": "..."}
        keys = sorted(raw)
        if keys != list(string.ascii_uppercase[: len(keys)]):
            raise StarVLMError(f"{where}: field 'options' keys must be A, B, C, ... (got {keys})")
        return tuple(str(raw[k]) for k in keys)
    if isinstance(raw, list):
        return tuple(str(o) for o in raw)
    raise StarVLMError(f"{where}: field 'options' must be a list, a mapping or null")


def _record(obj: Any, where: str, index: int) -> TADRecord:
    if not isinstance(obj, dict):
        raise StarVLMError(f"{where}: expected a JSON object")
    missing = [k for k in _REQUIRED if k not in obj]
    if missing:
        raise StarVLMError(f"{where}: missing field(s) {', '.join(missing)}")
    rec = TADRecord(id=str(obj.get("id", f"{obj['sample_token']}/{index}")), question=str(obj["question"]),
                    options=_options(obj["options"], where), answer=str(obj["answer"]).strip(),
                    scene_token=str(obj["scene_token"]), sample_token=str(obj["sample_token"]))
    if rec.options and rec.answer.upper() not in rec.letters:
        raise StarVLMError(f"{where}: field 'answer' {rec.answer!r} is not an option letter {rec.letters}")
    if not rec.options and normalise(rec.answer) not in _PHRASE_BY_NORM:
        raise StarVLMError(f"{where}: field 'answer' {rec.answer!r} is not one of {MOTION_PHRASES}")
    return rec


def read_tad(path: str | Path) -> list[TADRecord]:
    """TAD records from a JSON list or JSONL file; StarVLMError naming the file and field on bad input."""
    path = Path(path)
    if not path.is_file():
        raise StarVLMError(f"{path}: file not found")
    text = path.read_text(encoding="utf-8")
    try:
        data = json.loads(text) if text.lstrip().startswith("[") else [
            json.loads(line) for line in text.splitlines() if line.strip()]
    except json.JSONDecodeError as exc:
        raise StarVLMError(f"{path}: not valid JSON / JSONL: {exc.msg}") from None
    if not data:
        raise StarVLMError(f"{path}: no TAD records")
    records = [_record(obj, f"{path}: record {i}", i) for i, obj in enumerate(data)]
    if len({r.id for r in records}) != len(records):
        raise StarVLMError(f"{path}: duplicate record ids")
    return records


def exact_phrase(prediction: str) -> str | None:
    """The motion phrase the normalised prediction equals exactly, or None."""
    return _PHRASE_BY_NORM.get(normalise(prediction))


def first_option_letter(prediction: str, letters: Sequence[str]) -> str | None:
    """The first stand-alone capital letter in `prediction` that is a valid option ('B', '(B)', 'B.'), or None."""
    for found in re.finditer(r"(?<![A-Za-z])([A-Z])(?![A-Za-z])", prediction):
        if found.group(1) in letters:
            return found.group(1)
    return None


def score_tad(records: Sequence[TADRecord], predictions: Mapping[str, str]) -> dict[str, Any]:
    """{"exact_vqa": {n, correct, accuracy, n_missing}, "mcq": {...}}; missing or unmatched answers are wrong."""
    out: dict[str, Any] = {}
    for kind in ("exact_vqa", "mcq"):
        subset = [r for r in records if bool(r.options) == (kind == "mcq")]
        if not subset:
            continue
        correct = 0
        for r in subset:
            pred = predictions.get(r.id)
            if pred is None:
                continue
            if kind == "mcq":
                correct += first_option_letter(pred, r.letters) == r.answer.upper()
            else:
                correct += exact_phrase(pred) == _PHRASE_BY_NORM[normalise(r.answer)]
        out[kind] = {"n": len(subset), "correct": correct, "accuracy": correct / len(subset),
                     "n_missing": sum(r.id not in predictions for r in subset)}
    return out
