import json

import pytest

from star_vlm.cli import main as cli
from star_vlm.errors import StarVLMError
from star_vlm.evaluate.records import read_predictions, read_qa
from star_vlm.evaluate.synthetic import write_synthetic_qa


@pytest.fixture()
def qa(tmp_path):
    return write_synthetic_qa(tmp_path / "bench", n=6, seed=1, split="eval")


def test_read_qa_resolves_images(qa):
    records = read_qa(qa)
    assert len(records) == 6 and all(p.startswith(str(qa.parent)) for r in records for p in r.images)


def test_missing_field_names_file_line_and_field(qa, tmp_path):
    rows = [json.loads(line) for line in qa.read_text().splitlines()]
    del rows[2]["label"]
    bad = tmp_path / "bad.jsonl"
    bad.write_text("".join(json.dumps(r) + "\n" for r in rows))
    with pytest.raises(StarVLMError, match=r"bad\.jsonl:3: missing field\(s\) label"):
        read_qa(bad)


def test_empty_qa_file(tmp_path):
    empty = tmp_path / "empty.jsonl"
    empty.write_text("\n")
    with pytest.raises(StarVLMError, match="empty QA file"):
        read_qa(empty)


def test_prediction_file_needs_fields(tmp_path):
    bad = tmp_path / "pred.jsonl"
    bad.write_text('{"id": "a"}\n')
    with pytest.raises(StarVLMError, match=r"pred\.jsonl:1: each line needs fields 'id' and 'prediction'"):
        read_predictions(bad)


def test_score_command(qa, tmp_path, capsys):
    records = read_qa(qa)
    pred = tmp_path / "pred.jsonl"
    pred.write_text("".join(json.dumps({"id": r.id, "prediction": r.answer}) + "\n" for r in records))
    assert cli(["score", "--qa", str(qa), "--pred", str(pred), "--out", str(tmp_path / "out")]) == 0
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())["label"]["all"]
    assert m["motion"]["accuracy"] == 1.0 and m["radial_velocity"]["mae_mps"] == 0.0
    assert m["ego_velocity"]["mae_mps"] == 0.0


def test_score_command_mismatched_ids(qa, tmp_path, capsys):
    pred = tmp_path / "pred.jsonl"
    pred.write_text(json.dumps({"id": "nope", "prediction": "moving"}) + "\n")
    assert cli(["score", "--qa", str(qa), "--pred", str(pred), "--out", str(tmp_path / "out")]) == 2
    assert "not in the QA file" in capsys.readouterr().err


def test_score_prints_a_short_table_not_json(tmp_path, capsys):
    import json as _json

    from star_vlm.cli import main as cli
    from star_vlm.evaluate.synthetic import write_synthetic_qa

    qa = write_synthetic_qa(tmp_path / "qa", n=6, seed=0, split="eval")
    pred = tmp_path / "pred.jsonl"
    ids = [_json.loads(line)["id"] for line in qa.read_text().splitlines()]
    pred.write_text("".join(_json.dumps({"id": i, "prediction": "The point has motion state static."}) + "\n"
                            for i in ids))
    assert cli(["score", "--qa", str(qa), "--pred", str(pred), "--out", str(tmp_path / "o")]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert len(printed) <= 12 and not any(line.lstrip().startswith("{") for line in printed)
    assert printed[-1].endswith("metrics.json") and (tmp_path / "o" / "metrics.json").is_file()
