"""The tiny default: a randomly initialised Qwen3-VL of the real architecture, small enough to train on a CPU.

Same classes as Qwen3-VL-4B (vision tower with DeepStack, 2x2 patch merger, interleaved M-RoPE text decoder);
only the sizes differ. The tokenizer is a byte-level BPE trained on the QA text; the chat template is TRL's
Qwen3-VL template.
"""
from __future__ import annotations

from typing import Iterable

import torch
from transformers import Qwen3VLConfig, Qwen3VLForConditionalGeneration
from transformers.models.qwen2_vl.image_processing_pil_qwen2_vl import Qwen2VLImageProcessorPil

from star_vlm.models.processor import StarQwen3VLProcessor, qwen3_vl_chat_template
from star_vlm.models.tokenizer import EOS_TOKEN, PAD_TOKEN, train_bpe_tokenizer
from typedyaml import StrictModel


class TinyModelConfig(StrictModel):
    """Sizes of the tiny Qwen3-VL (text decoder + vision tower)."""

    vocab_size: int = 512
    hidden_size: int = 96
    intermediate_size: int = 256
    num_hidden_layers: int = 2
    num_attention_heads: int = 4
    num_key_value_heads: int = 2
    head_dim: int = 24
    vision_depth: int = 2
    vision_hidden_size: int = 64
    vision_intermediate_size: int = 128
    vision_num_heads: int = 4
    patch_size: int = 16  # pixels per patch side, as in Qwen3-VL
    vision_position_grid: int = 16  # learned vision position embeddings on a grid of this side (interpolated)


def _mrope_section(head_dim: int) -> list[int]:
    """Split head_dim/2 rotary frequencies over (t, h, w) as Qwen3-VL does (24, 20, 20 of 64 for head_dim 128)."""
    half = head_dim // 2
    hw = (half * 5) // 16
    return [half - 2 * hw, hw, hw]


def tiny_qwen3vl_config(cfg: TinyModelConfig, tokenizer) -> Qwen3VLConfig:
    ids = {t: tokenizer.convert_tokens_to_ids(t) for t in
           ("<|image_pad|>", "<|video_pad|>", "<|vision_start|>", "<|vision_end|>")}
    text = dict(vocab_size=len(tokenizer), hidden_size=cfg.hidden_size, intermediate_size=cfg.intermediate_size,
                num_hidden_layers=cfg.num_hidden_layers, num_attention_heads=cfg.num_attention_heads,
                num_key_value_heads=cfg.num_key_value_heads, head_dim=cfg.head_dim, max_position_embeddings=8192,
                pad_token_id=tokenizer.pad_token_id,
                rope_parameters={"rope_type": "default", "rope_theta": 10000.0,
                                 "mrope_section": _mrope_section(cfg.head_dim), "mrope_interleaved": True})
    vision = dict(depth=cfg.vision_depth, hidden_size=cfg.vision_hidden_size,
                  intermediate_size=cfg.vision_intermediate_size, num_heads=cfg.vision_num_heads,
                  patch_size=cfg.patch_size, spatial_merge_size=2, temporal_patch_size=2,
                  out_hidden_size=cfg.hidden_size, num_position_embeddings=cfg.vision_position_grid ** 2,
                  deepstack_visual_indexes=[cfg.vision_depth - 1])
    return Qwen3VLConfig(text_config=text, vision_config=vision, image_token_id=ids["<|image_pad|>"],
                         video_token_id=ids["<|video_pad|>"], vision_start_token_id=ids["<|vision_start|>"],
                         vision_end_token_id=ids["<|vision_end|>"], tie_word_embeddings=True)


def build_tiny(texts: Iterable[str], cfg: TinyModelConfig, seed: int, min_pixels: int, max_pixels: int):
    """(model float32, processor) for a fresh tiny Qwen3-VL; weights drawn from torch's generator seeded by `seed`."""
    tokenizer = train_bpe_tokenizer(texts, cfg.vocab_size)
    image_processor = Qwen2VLImageProcessorPil(
        patch_size=cfg.patch_size, merge_size=2, temporal_patch_size=2, image_mean=[0.5] * 3, image_std=[0.5] * 3,
        size={"shortest_edge": int(min_pixels), "longest_edge": int(max_pixels)})
    processor = StarQwen3VLProcessor(image_processor=image_processor, tokenizer=tokenizer,
                                     chat_template=qwen3_vl_chat_template())
    torch.manual_seed(seed)
    model = Qwen3VLForConditionalGeneration(tiny_qwen3vl_config(cfg, tokenizer)).float()
    eos = [tokenizer.convert_tokens_to_ids(EOS_TOKEN), tokenizer.convert_tokens_to_ids(PAD_TOKEN)]
    model.generation_config.eos_token_id = eos
    model.generation_config.pad_token_id = tokenizer.pad_token_id
    model.generation_config.do_sample = False
    return model, processor
