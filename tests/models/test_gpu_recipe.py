"""The GPU recipe's config runs on CPU for 2 steps at tiny width (same code path, same input options)."""
import json

from star_vlm.evaluate.synthetic import write_synthetic_qa
from star_vlm.train import train
from star_vlm.train_config import load_train_config

TINY_WIDTH = ["model.tiny.vocab_size=400", "model.tiny.hidden_size=64", "model.tiny.intermediate_size=128",
              "model.tiny.num_hidden_layers=1", "model.tiny.num_attention_heads=4", "model.tiny.num_key_value_heads=2",
              "model.tiny.head_dim=16", "model.tiny.vision_depth=1", "model.tiny.vision_hidden_size=32",
              "model.tiny.vision_intermediate_size=64", "model.tiny.vision_num_heads=2",
              "model.tiny.vision_position_grid=8"]


def test_gpu_small_config_two_cpu_steps(tmp_path):
    qa = write_synthetic_qa(tmp_path / "qa", n=9, seed=0, size=(96, 64))
    cfg = load_train_config("configs/train/gpu_small.yaml", [
        f"output_dir={tmp_path / 'run'}", f"data.qa_files=[{qa}]", "data.num_workers=0", "data.max_pixels=4096",
        "data.marker_crop_px=32", "optim.max_steps=2", "optim.batch_size=3", "optim.warmup_steps=1", *TINY_WIDTH])
    assert cfg.model.bf16 and cfg.data.stack_frames and cfg.data.cache_images  # the GPU settings are kept
    final = train(cfg)
    meta = json.loads((final / "star_vlm_meta.json").read_text())
    assert meta["steps"] == 2 and meta["final_loss"] > 0
    assert meta["train_config"]["optim"]["batch_size"] == 3


def test_gpu_small_model_has_30_to_100_million_parameters():
    import torch
    from transformers import Qwen3VLForConditionalGeneration

    from star_vlm.models.tiny import tiny_qwen3vl_config
    from star_vlm.models.tokenizer import train_bpe_tokenizer

    cfg = load_train_config("configs/train/gpu_small.yaml")
    tokenizer = train_bpe_tokenizer(["The point has radial velocity -1.25 m/s."] * 4, cfg.model.tiny.vocab_size)
    with torch.device("meta"):
        model = Qwen3VLForConditionalGeneration(tiny_qwen3vl_config(cfg.model.tiny, tokenizer))
    n = sum(p.numel() for p in model.parameters())
    assert 30e6 <= n <= 100e6, n
