"""Torchvision-free Qwen-VL processors (image processor + tokenizer + chat template, no video processor).

This module imports transformers only, never star_vlm: `save_model` copies it beside every checkpoint as
`processing_star_vlm.py` and names it in `processor_config.json`'s `auto_map`, so a process that never imported
star_vlm gets the full processor with `AutoProcessor.from_pretrained(ckpt, trust_remote_code=True)`.
"""
from transformers.models.qwen2_5_vl.processing_qwen2_5_vl import Qwen2_5_VLProcessor
from transformers.models.qwen3_vl.processing_qwen3_vl import Qwen3VLProcessor


class _WithoutVideo:
    """Mixin for a Qwen-VL processor class: image processor and tokenizer only (the video one needs torchvision)."""

    @classmethod
    def get_attributes(cls):
        return ["image_processor", "tokenizer"]

    def __init__(self, image_processor=None, tokenizer=None, chat_template=None, **kwargs):
        kwargs.pop("video_processor", None)
        super().__init__(image_processor=image_processor, tokenizer=tokenizer, video_processor=None,
                         chat_template=chat_template, **kwargs)


class StarQwen3VLProcessor(_WithoutVideo, Qwen3VLProcessor):
    """Qwen3-VL processor without the video processor."""


class StarQwen25VLProcessor(_WithoutVideo, Qwen2_5_VLProcessor):
    """Qwen2.5-VL processor without the video processor."""
