"""Qwen-VL models: loading local checkpoints (Qwen2.5-VL, Qwen3-VL), the tiny local Qwen3-VL, its tokenizer and the
torchvision-free processors."""
from star_vlm.models.loading import LoraSettings, checkpoint_model_type, default_dtype, load_model, save_model
from star_vlm.models.tiny import TinyModelConfig, build_tiny

__all__ = ["LoraSettings", "TinyModelConfig", "build_tiny", "checkpoint_model_type", "default_dtype", "load_model",
           "save_model"]
