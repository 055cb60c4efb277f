"""Load a local Qwen2.5-VL / Qwen3-VL checkpoint directory: bf16 on GPU, float32 on CPU, optional LoRA (peft)."""
from __future__ import annotations

import json
from pathlib import Path

import torch
from transformers import Qwen2_5_VLForConditionalGeneration, Qwen3VLForConditionalGeneration

from star_vlm.errors import StarVLMError
from star_vlm.jsonio import write_json
from star_vlm.models.processor import load_processor, save_processor
from typedyaml import StrictModel

MODEL_CLASS_BY_TYPE = {"qwen3_vl": Qwen3VLForConditionalGeneration,
                       "qwen2_5_vl": Qwen2_5_VLForConditionalGeneration}


class LoraSettings(StrictModel):
    """LoRA on the language model's attention and MLP projections (the vision tower stays frozen)."""

    r: int = 16
    alpha: int = 32
    dropout: float = 0.05
    target_modules: tuple[str, ...] = ("q_proj", "k_proj", "v_proj", "o_proj", "gate_proj", "up_proj", "down_proj")


def checkpoint_model_type(path: str | Path) -> str:
    """'qwen3_vl' or 'qwen2_5_vl' from PATH/config.json; StarVLMError for anything else."""
    path = Path(path)
    config = path / "config.json"
    if not config.is_file():
        raise StarVLMError(f"{path}: not a Hugging Face checkpoint directory (no config.json)")
    try:
        model_type = json.loads(config.read_text(encoding="utf-8")).get("model_type")
    except json.JSONDecodeError as exc:
        raise StarVLMError(f"{config}: not valid JSON: {exc.msg}") from None
    if model_type not in MODEL_CLASS_BY_TYPE:
        raise StarVLMError(f"{config}: field 'model_type' is {model_type!r}; a Qwen-VL checkpoint is one of "
                           f"{', '.join(MODEL_CLASS_BY_TYPE)}")
    return model_type


def default_dtype(device: torch.device) -> torch.dtype:
    """bf16 on a GPU that supports it, float32 otherwise (CPU)."""
    if device.type == "cuda" and torch.cuda.is_bf16_supported():
        return torch.bfloat16
    return torch.float32


def set_determinism(threads: int = 2) -> None:
    """Same config + seed = same result: a fixed intra-op thread count and torch's deterministic kernels."""
    torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(True, warn_only=True)


def add_lora(model, lora: LoraSettings):
    """Wrap `model` with trainable LoRA adapters; only the adapters require gradients."""
    from peft import LoraConfig, get_peft_model

    config = LoraConfig(r=lora.r, lora_alpha=lora.alpha, lora_dropout=lora.dropout,
                        target_modules=r".*language_model.*\.(" + "|".join(lora.target_modules) + ")$")
    return get_peft_model(model, config)


def load_model(path: str | Path, device: torch.device | str = "cpu", lora: LoraSettings | None = None):
    """(model, processor) from a local Qwen-VL checkpoint directory, on `device`, in its default dtype."""
    device = torch.device(device)
    model_type = checkpoint_model_type(path)
    try:
        model = MODEL_CLASS_BY_TYPE[model_type].from_pretrained(path, dtype=default_dtype(device))
    except (OSError, ValueError) as exc:
        raise StarVLMError(f"{path}: cannot load the {model_type} weights: {exc}") from None
    processor = load_processor(path, model_type)
    model.to(device)
    if lora is not None:
        model = add_lora(model, lora)
    return model, processor


def save_model(model, processor, out_dir: str | Path, meta: dict) -> Path:
    """save_pretrained model (LoRA merged) and processor to `out_dir`, plus star_vlm_meta.json; returns out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if hasattr(model, "merge_and_unload"):
        model = model.merge_and_unload()
    model.save_pretrained(out)
    save_processor(processor, out)
    write_json(out / "star_vlm_meta.json", meta)
    return out
