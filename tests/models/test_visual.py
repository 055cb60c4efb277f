"""Visual inputs: the cached path gives the processor's own batch; crops and stacked frames hold the pixels they
claim (checked against the image files directly); the options leave the QA files and the scorer's input unchanged."""
import hashlib

import numpy as np
import pytest
import torch
from PIL import Image

from star_vlm.evaluate.records import read_qa
from star_vlm.evaluate.synthetic import write_synthetic_qa
from star_vlm.models import TinyModelConfig, build_tiny
from star_vlm.models.visual import VisualEncoder, VisualOptions

SMALL = TinyModelConfig(vocab_size=400, hidden_size=64, intermediate_size=128, num_hidden_layers=2,
                        num_attention_heads=4, num_key_value_heads=2, head_dim=16, vision_depth=1,
                        vision_hidden_size=32, vision_intermediate_size=64, vision_num_heads=2)
PIXELS = 64 * 64


@pytest.fixture(scope="module")
def qa(tmp_path_factory):
    return write_synthetic_qa(tmp_path_factory.mktemp("qa"), n=6, seed=0, size=(96, 64))


@pytest.fixture(scope="module")
def tiny(qa):
    records = read_qa(qa)
    return records, build_tiny([r.question + " " + r.answer for r in records], SMALL, 0, 1024, PIXELS)


def test_cached_encoder_equals_the_processor(tiny):
    records, (_, processor) = tiny
    texts, images = [], []
    for r in records:  # the processor's own path, written out independently of VisualEncoder
        content = [{"type": "image"} for _ in r.images] + [{"type": "text", "text": r.question.replace("<image>", "")}]
        texts.append(processor.apply_chat_template([{"role": "user", "content": content}], tokenize=False,
                                                   add_generation_prompt=True))
        images += [Image.open(p).convert("RGB") for p in r.images]
    processor.tokenizer.padding_side = "left"
    expected = processor(text=texts, images=images, return_tensors="pt", padding=True)
    for cache in (False, True):
        encoder = VisualEncoder(processor, VisualOptions(2, PIXELS, cache_images=cache))
        encoder.prepare(records)
        got = encoder.encode(records, with_answer=False, padding_side="left")
        for key in ("input_ids", "attention_mask", "pixel_values", "image_grid_thw"):
            assert torch.equal(got[key], expected[key]), key


def test_marker_crop_is_the_window_at_working_resolution(tiny):
    records, (_, processor) = tiny
    encoder = VisualEncoder(processor, VisualOptions(2, PIXELS, marker_crop_px=32, cache_images=True))
    from dataclasses import replace

    from star_vlm.config import MarkerSection

    record = replace(next(r for r in records if r.pixel is not None), marker=MarkerSection(length_px=12, head_px=5))
    encoder.prepare([record])
    crops = encoder._crops[record.id]
    x, y = record.pixel
    earlier = np.asarray(Image.open(record.images[0]).convert("RGB"))
    x0, y0 = min(max(x - 16, 0), 96 - 32), min(max(y - 16, 0), 64 - 32)
    assert crops[0].shape == (32, 32, 3)
    assert np.array_equal(crops[0], earlier[y0:y0 + 32, x0:x0 + 32])
    tip = crops[1][y - y0, x - x0]
    assert tuple(tip) == (255, 0, 0)  # the arrow's tip is the queried pixel, drawn red
    items = encoder.visual_items(record)
    assert [g for _, g in items] == [(1, 2, 4), (1, 2, 4), (1, 2, 2), (1, 2, 2)]  # 2 frames (resized to 4096 px), 2 crops


def test_unmarked_crops_are_the_clean_windows(tiny, tmp_path):
    from dataclasses import replace

    records, (_, processor) = tiny
    record = next(r for r in records if r.pixel is not None)
    x, y = record.pixel
    marked = np.asarray(Image.open(record.clean_image).convert("RGB")).copy()
    marked[max(0, y - 3):y + 4, max(0, x - 3):x + 4] = (255, 0, 0)  # a marked keyframe file: red square at the pixel
    Image.fromarray(marked).save(tmp_path / "marked.png")
    record = replace(record, images=(*record.images[:-1], str(tmp_path / "marked.png")), marker=None)
    x0, y0 = min(max(x - 16, 0), 96 - 32), min(max(y - 16, 0), 64 - 32)
    window = (slice(y0, y0 + 32), slice(x0, x0 + 32))
    for crop_marker, keyframe in ((True, marked), (False, np.asarray(Image.open(record.clean_image).convert("RGB")))):
        encoder = VisualEncoder(processor, VisualOptions(2, PIXELS, marker_crop_px=32, cache_images=True,
                                                         crop_marker=crop_marker))
        encoder.prepare([record])
        earlier, key = encoder._crops[record.id]
        assert np.array_equal(earlier, np.asarray(Image.open(record.images[0]).convert("RGB"))[window])
        assert np.array_equal(key, keyframe[window])  # read from the files directly
    assert tuple(key[y - y0, x - x0]) != (255, 0, 0)  # unmarked: the red mark is not in the crop


def test_stacked_frames_hold_both_frames_in_the_temporal_slices(tiny):
    records, (_, processor) = tiny
    plain = VisualEncoder(processor, VisualOptions(2, PIXELS))
    stacked = VisualEncoder(processor, VisualOptions(2, PIXELS, stack_frames=True))
    record = records[0]
    (a, grid), (b, _) = plain.visual_items(record)
    [(s, sgrid)] = stacked.visual_items(record)
    assert sgrid == grid
    s = s.reshape(len(s), 3, 2, 16, 16)
    assert np.array_equal(s[:, :, 0], a.reshape(len(a), 3, 2, 16, 16)[:, :, 0])
    assert np.array_equal(s[:, :, 1], b.reshape(len(b), 3, 2, 16, 16)[:, :, 1])
    assert not np.array_equal(s[:, :, 0], s[:, :, 1])  # the frames differ: the patch sees the motion


def test_options_leave_the_qa_file_untouched_and_training_is_seeded(qa, tmp_path):
    from star_vlm.train import train
    from star_vlm.train_config import TrainConfig

    before = hashlib.sha256(qa.read_bytes()).hexdigest()
    records_before = read_qa(qa)
    cfg = TrainConfig.model_validate(dict(
        output_dir=str(tmp_path / "run"), model=dict(tiny=SMALL.model_dump()),
        data=dict(qa_files=[str(qa)], sources=["radar", "anno", "ego"],
                  mixture=dict(motion=1, radial_velocity=1, ego_velocity=1), min_pixels=1024, max_pixels=PIXELS,
                  cache_images=True, marker_crop_px=32, crop_marker=False, stack_frames=True),
        optim=dict(max_steps=2, batch_size=3, warmup_steps=1), save_every_steps=10))
    first = train(cfg)
    assert hashlib.sha256(qa.read_bytes()).hexdigest() == before
    assert read_qa(qa) == records_before
    again = train(cfg.model_copy(update={"output_dir": str(tmp_path / "again")}))  # same seed, same weights
    from safetensors.torch import load_file

    a, b = load_file(first / "model.safetensors"), load_file(again / "model.safetensors")
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_bad_crop_side_is_refused(tiny):
    from star_vlm.errors import StarVLMError

    _, (_, processor) = tiny
    with pytest.raises(StarVLMError, match="multiple of 32"):
        VisualEncoder(processor, VisualOptions(2, PIXELS, marker_crop_px=40))
