"""Parse raw model answers: the motion word and the velocity number (m/s). Unparseable -> None (counted in na_rate)."""
from __future__ import annotations

import re

_MINUS_SIGNS = "\u2212\u2012\u2013\ufe63\uff0d"  # Unicode minus and dash look-alikes -> ASCII '-'
_NUMBER = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)"
_MOTION_TEMPLATE = re.compile(r"motion\s+state\s+(?:is\s+)?(moving|static)\b", re.IGNORECASE)
_MOTION_WORD = re.compile(r"\b(moving|static)\b", re.IGNORECASE)
_VELOCITY_TEMPLATE = re.compile(rf"velocity\s+(?:is\s+|of\s+)?({_NUMBER})\s*m\s*/\s*s\b", re.IGNORECASE)
_VELOCITY_UNIT = re.compile(rf"(?<![\w.])({_NUMBER})\s*m\s*/\s*s\b", re.IGNORECASE)
_BARE_NUMBER = re.compile(rf"\s*({_NUMBER})\s*\.?\s*")


def _normalise_signs(text: str) -> str:
    return text.translate({ord(c): "-" for c in _MINUS_SIGNS})


def parse_motion(text: str) -> str | None:
    """'moving' / 'static' from the answer template, or from the one motion word present; None if absent or both."""
    found = _MOTION_TEMPLATE.search(text)
    if found:
        return found.group(1).lower()
    words = {w.lower() for w in _MOTION_WORD.findall(text)}
    return words.pop() if len(words) == 1 else None


def parse_velocity_mps(text: str) -> float | None:
    """The signed number before 'm/s' (template 'velocity Y m/s' first), or a bare number answer; else None."""
    text = _normalise_signs(text)
    found = _VELOCITY_TEMPLATE.search(text) or _VELOCITY_UNIT.search(text)
    if found is None:
        found = _BARE_NUMBER.fullmatch(text)
    return None if found is None else float(found.group(1))


def parse_answer(task: str, text: str) -> str | float | None:
    """Dispatch on the QA task: motion -> word, radial_velocity / ego_velocity -> m/s."""
    return parse_motion(text) if task == "motion" else parse_velocity_mps(text)
