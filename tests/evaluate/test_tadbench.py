import json

import pytest

from star_vlm.errors import StarVLMError
from star_vlm.evaluate.tadbench import exact_phrase, first_option_letter, read_tad, score_tad


def write(tmp_path, rows, jsonl=True):
    path = tmp_path / ("tad.jsonl" if jsonl else "tad.json")
    path.write_text("".join(json.dumps(r) + "\n" for r in rows) if jsonl else json.dumps(rows))
    return path


ROWS = [
    {"id": "e1", "question": "What is the ego motion?", "options": None, "answer": "Turn left",
     "scene_token": "s", "sample_token": "a"},
    {"id": "e2", "question": "?", "options": [], "answer": "Straight, constant speed", "scene_token": "s",
     "sample_token": "b"},
    {"id": "e3", "question": "?", "options": None, "answer": "Stopped", "scene_token": "s", "sample_token": "c"},
    {"id": "m1", "question": "Which?", "options": ["Starting", "Stopping", "Stopped"], "answer": "B",
     "scene_token": "s", "sample_token": "d"},
    {"id": "m2", "question": "Which?", "options": {"A": "x", "B": "y", "C": "z", "D": "w"}, "answer": "D",
     "scene_token": "s", "sample_token": "e"},
    {"id": "m3", "question": "Which?", "options": ["p", "q"], "answer": "A", "scene_token": "s",
     "sample_token": "f"},
]


def test_normalised_exact_match_and_letters():
    assert exact_phrase("  straight constant speed. ") == "Straight, constant speed"
    assert exact_phrase("TURN LEFT!") == "Turn left"
    assert exact_phrase("It turns left") is None
    assert first_option_letter("(B) Stopping", "ABC") == "B"
    assert first_option_letter("Answer: E or C", "ABCD") == "C"  # E is not a valid option
    assert first_option_letter("Bad", "ABC") is None


def test_score_tad(tmp_path):
    records = read_tad(write(tmp_path, ROWS))
    preds = {"e1": "turn left.", "e2": "Straight, constant speed", "e3": "stopping", "m1": "B.", "m2": "A"}
    out = score_tad(records, preds)  # m3 missing -> wrong
    assert out["exact_vqa"] == {"n": 3, "correct": 2, "accuracy": pytest.approx(2 / 3), "n_missing": 0}
    assert out["mcq"] == {"n": 3, "correct": 1, "accuracy": pytest.approx(1 / 3), "n_missing": 1}
    assert [r.id for r in read_tad(write(tmp_path, ROWS, jsonl=False))] == [r["id"] for r in ROWS]


def test_bad_tad_records(tmp_path):
    with pytest.raises(StarVLMError, match="options"):
        read_tad(write(tmp_path, [{k: v for k, v in ROWS[0].items() if k != "options"}]))
    with pytest.raises(StarVLMError, match="not an option letter"):
        read_tad(write(tmp_path, [{**ROWS[3], "answer": "E"}]))
    with pytest.raises(StarVLMError, match="not one of"):
        read_tad(write(tmp_path, [{**ROWS[0], "answer": "Flying"}]))
