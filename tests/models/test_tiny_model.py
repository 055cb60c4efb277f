import json

import pytest
import torch

from star_vlm.errors import StarVLMError
from star_vlm.evaluate.generate import generate
from star_vlm.evaluate.records import read_qa
from star_vlm.evaluate.synthetic import write_synthetic_qa
from star_vlm.models import TinyModelConfig, build_tiny, load_model, save_model
from star_vlm.models.inputs import IGNORE_INDEX, train_batch
from star_vlm.models.visual import VisualEncoder, VisualOptions

SMALL = TinyModelConfig(vocab_size=400, hidden_size=64, intermediate_size=128, num_hidden_layers=2,
                        num_attention_heads=4, num_key_value_heads=2, head_dim=16, vision_depth=1,
                        vision_hidden_size=32, vision_intermediate_size=64, vision_num_heads=2)


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    return read_qa(write_synthetic_qa(tmp_path_factory.mktemp("qa"), n=6, seed=0, size=(64, 48)))


@pytest.fixture(scope="module")
def tiny(records):
    return build_tiny([r.question + " " + r.answer for r in records], SMALL, 0, 1024, 64 * 64)


def test_answer_mask_is_answer_plus_end_token(tiny, records):
    model, processor = tiny
    batch = train_batch(VisualEncoder(processor, VisualOptions(2, 64 * 64)), records[:3])
    for row, rec in enumerate(records[:3]):
        kept = batch["labels"][row][batch["labels"][row] != IGNORE_INDEX]
        assert processor.tokenizer.decode(kept) == rec.answer + "<|im_end|>"
        assert int((batch["input_ids"][row] == model.config.image_token_id).sum()) > 0  # frames in the prompt
    assert batch["image_grid_thw"].shape == (6, 3)  # 3 records x 2 frames


def test_save_reload_generate_round_trip(tiny, records, tmp_path):
    model, processor = tiny
    out = save_model(model, processor, tmp_path / "ck", {"note": "test"})
    reloaded, proc2 = load_model(out)
    assert type(reloaded).__name__ == "Qwen3VLForConditionalGeneration"
    assert reloaded.dtype == torch.float32
    for a, b in zip(model.state_dict().values(), reloaded.state_dict().values()):
        assert torch.equal(a, b)
    first = generate(model, processor, records, batch_size=3, max_new_tokens=6, max_pixels=64 * 64)
    again = generate(reloaded, proc2, records, batch_size=3, max_new_tokens=6, max_pixels=64 * 64)
    assert first == again and set(first) == {r.id for r in records}
    alone = generate(reloaded, proc2, records[:1], batch_size=1, max_new_tokens=6, max_pixels=64 * 64)
    assert alone[records[0].id] == first[records[0].id]  # left padding does not change the answer


def test_not_a_qwen_checkpoint(tmp_path):
    with pytest.raises(StarVLMError, match="no config.json"):
        load_model(tmp_path)
    (tmp_path / "config.json").write_text(json.dumps({"model_type": "llama"}))
    with pytest.raises(StarVLMError, match="'model_type' is 'llama'"):
        load_model(tmp_path)


def test_eval_command_rejects_a_non_checkpoint(tmp_path, capsys):
    from star_vlm.cli import main as cli

    qa = write_synthetic_qa(tmp_path / "qa", n=3, seed=0, split="eval")
    assert cli(["eval", "--model", str(tmp_path), "--qa", str(qa), "--out", str(tmp_path / "o")]) == 2
    assert "not a Hugging Face checkpoint directory" in capsys.readouterr().err
