"""Qwen-VL processors that need no torchvision: the PIL image processor, the tokenizer and the chat template only.

The stock Qwen processors also build a video processor, which needs torchvision (never installed beside CPU
torch). Frames therefore go in as several images. The classes live in `hf_processing` (transformers-only code that
is saved beside every checkpoint); they are registered with AutoProcessor here only when torchvision is absent, so a
machine that has it keeps the stock classes.
"""
from __future__ import annotations

import json
from pathlib import Path

from transformers import AutoProcessor, AutoTokenizer
from transformers.models.qwen2_5_vl.configuration_qwen2_5_vl import Qwen2_5_VLConfig
from transformers.models.qwen2_vl.image_processing_pil_qwen2_vl import Qwen2VLImageProcessorPil
from transformers.models.qwen3_vl.configuration_qwen3_vl import Qwen3VLConfig
from transformers.utils import is_torchvision_available

from star_vlm.errors import StarVLMError
from star_vlm.models.hf_processing import StarQwen25VLProcessor, StarQwen3VLProcessor

REMOTE_CODE_FILE = "processing_star_vlm.py"  # hf_processing.py as saved beside a checkpoint
TRL_CHAT_TEMPLATE = "qwen3_vl.jinja"  # TRL ships the real Qwen3-VL chat template under trl/chat_templates/
PROCESSOR_BY_MODEL_TYPE = {"qwen3_vl": StarQwen3VLProcessor, "qwen2_5_vl": StarQwen25VLProcessor}

if not is_torchvision_available():
    AutoProcessor.register(Qwen3VLConfig, StarQwen3VLProcessor, exist_ok=True)
    AutoProcessor.register(Qwen2_5_VLConfig, StarQwen25VLProcessor, exist_ok=True)


def qwen3_vl_chat_template() -> str:
    """The Qwen3-VL chat template as shipped by TRL."""
    import trl

    path = Path(trl.__file__).parent / "chat_templates" / TRL_CHAT_TEMPLATE
    if not path.is_file():
        raise StarVLMError(f"{path}: TRL's Qwen3-VL chat template not found (is trl installed?)")
    return path.read_text(encoding="utf-8")


def _chat_template(path: Path, tokenizer) -> str:
    jinja = path / "chat_template.jinja"
    if jinja.is_file():
        return jinja.read_text(encoding="utf-8")
    as_json = path / "chat_template.json"
    if as_json.is_file():
        return json.loads(as_json.read_text(encoding="utf-8"))["chat_template"]
    if getattr(tokenizer, "chat_template", None):
        return tokenizer.chat_template
    raise StarVLMError(f"{path}: no chat template (chat_template.jinja, chat_template.json or in the tokenizer)")


def load_processor(path: str | Path, model_type: str):
    """The image-only processor for checkpoint `path` of `model_type` ('qwen3_vl' or 'qwen2_5_vl')."""
    path = Path(path)
    try:
        image_processor = Qwen2VLImageProcessorPil.from_pretrained(path)
        tokenizer = AutoTokenizer.from_pretrained(path)
    except (OSError, ValueError) as exc:
        raise StarVLMError(f"{path}: cannot load the image processor / tokenizer: {exc}") from None
    return PROCESSOR_BY_MODEL_TYPE[model_type](image_processor=image_processor, tokenizer=tokenizer,
                                               chat_template=_chat_template(path, tokenizer))


def save_processor(processor, out_dir: str | Path) -> None:
    """save_pretrained, plus the processor code beside it and an `auto_map` entry naming it, so that
    `AutoProcessor.from_pretrained(out_dir, trust_remote_code=True)` works without star_vlm and without torchvision."""
    import shutil

    from star_vlm.jsonio import write_json
    from star_vlm.models import hf_processing

    out = Path(out_dir)
    processor.save_pretrained(out)
    shutil.copyfile(hf_processing.__file__, out / REMOTE_CODE_FILE)
    config_path = out / "processor_config.json"
    config = json.loads(config_path.read_text(encoding="utf-8"))
    config["auto_map"] = {"AutoProcessor": f"{Path(REMOTE_CODE_FILE).stem}.{type(processor).__name__}"}
    write_json(config_path, config)


def set_pixel_budget(processor, min_pixels: int, max_pixels: int) -> None:
    """Resize every frame to between `min_pixels` and `max_pixels` pixels (aspect kept, multiples of the patch)."""
    processor.image_processor.size = {"shortest_edge": int(min_pixels), "longest_edge": int(max_pixels)}
