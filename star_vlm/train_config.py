"""Typed training configuration (`configs/train/*.yaml`), loaded and validated in one place."""
from __future__ import annotations

from pathlib import Path
from typing import Literal

import pydantic

from star_vlm.models.loading import LoraSettings
from star_vlm.models.tiny import TinyModelConfig
from typedyaml import StrictModel, load_config


class ModelSettings(StrictModel):
    """`path`: a local Qwen2.5-VL / Qwen3-VL checkpoint dir; null builds the tiny Qwen3-VL from `tiny`."""

    path: str | None = None
    tiny: TinyModelConfig = TinyModelConfig()
    lora: LoraSettings | None = None
    gradient_checkpointing: bool = False  # forced off on CPU
    bf16: bool = True  # on GPUs that support it; forced off on CPU


class TaskMixture(StrictModel):
    """Relative share of each task in the drawn training samples (normalised over tasks that have records)."""

    motion: float = pydantic.Field(1.0, ge=0)
    radial_velocity: float = pydantic.Field(1.0, ge=0)
    ego_velocity: float = pydantic.Field(0.0, ge=0)


class DataSettings(StrictModel):
    qa_files: tuple[str, ...]  # STAR-Bench JSONL files (`star-vlm bench` output)
    split: str = "train"
    sources: tuple[Literal["radar", "anno", "ego"], ...] = ("radar",)
    mixture: TaskMixture = TaskMixture()
    balance_motion: bool = False  # draw motion records by class first (see moving_share)
    balance_velocity: bool = False  # draw radial-velocity records by the motion class of their point too
    moving_share: float = pydantic.Field(0.5, gt=0, lt=1)  # with balance_*: share of 'moving' draws
    max_frames: int = pydantic.Field(2, ge=1)  # last K frames of each record (keyframe last)
    min_pixels: int = pydantic.Field(32 * 32, ge=1)  # per frame, after resizing
    max_pixels: int = pydantic.Field(128 * 128, ge=1)
    num_workers: int = pydantic.Field(0, ge=0)  # DataLoader workers for decoding + image processing
    # Input options (star_vlm.models.visual); leave them off for real checkpoints, which expect the records' images.
    cache_images: bool = False  # processor patches of shared frames (and marker crops) computed once, kept in memory
    marker_crop_px: int = pydantic.Field(0, ge=0)  # > 0: a crop of this side around the queried pixel, per frame
    crop_marker: bool = True  # with marker_crop_px: the arrow drawn on the keyframe crop (False: crops unmarked)
    stack_frames: bool = False  # the 2 frames as the temporal slices of one patch (as Qwen-VL encodes video)

    @pydantic.model_validator(mode="after")
    def _check(self) -> "DataSettings":
        if not self.qa_files:
            raise ValueError("data.qa_files is empty")
        if self.min_pixels > self.max_pixels:
            raise ValueError("data.min_pixels > data.max_pixels")
        return self


class OptimSettings(StrictModel):
    lr: float = pydantic.Field(1e-3, gt=0)
    weight_decay: float = pydantic.Field(0.0, ge=0)
    betas: tuple[float, float] = (0.9, 0.95)
    schedule: Literal["cosine", "linear", "constant"] = "cosine"
    warmup_steps: int = pydantic.Field(10, ge=0)
    min_lr_ratio: float = pydantic.Field(0.1, ge=0, le=1)
    batch_size: int = pydantic.Field(8, ge=1)  # per process, per micro-step
    grad_accum_steps: int = pydantic.Field(1, ge=1)
    max_steps: int = pydantic.Field(100, ge=1)  # optimizer steps
    max_grad_norm: float = pydantic.Field(1.0, gt=0)


class TrainConfig(StrictModel):
    seed: int = 0
    output_dir: str = "runs/train"
    model: ModelSettings = ModelSettings()
    data: DataSettings
    optim: OptimSettings = OptimSettings()
    save_every_steps: int = pydantic.Field(50, ge=1)
    keep_checkpoints: int = pydantic.Field(2, ge=1)
    log_every_steps: int = pydantic.Field(5, ge=1)
    resume: bool = True  # continue from the newest checkpoint in output_dir if there is one
    torch_threads: int = pydantic.Field(2, ge=1)  # intra-op threads on CPU: results depend on the thread count


def load_train_config(path: str | Path, overrides: list[str] | None = None) -> TrainConfig:
    """TrainConfig from YAML + `key.path=value` overrides (paths in it are relative to the working directory)."""
    return load_config(TrainConfig, path, overrides)
