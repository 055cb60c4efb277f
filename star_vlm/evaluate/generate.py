"""Batched greedy generation: QA records -> {id: raw model text}, written as `{"id", "prediction"}` JSONL."""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any, Mapping, Sequence

import torch
from tqdm import tqdm

from star_vlm.evaluate.metrics import score
from star_vlm.evaluate.records import QARecord, read_qa_files, select_split, write_predictions
from star_vlm.models.inputs import prompt_batch
from star_vlm.models.visual import VisualEncoder, VisualOptions
from star_vlm.jsonio import write_json


@torch.no_grad()
def generate(model, processor, records: Sequence[QARecord], batch_size: int = 8, max_new_tokens: int = 32,
             max_frames: int = 2, max_pixels: int = 128 * 128, options: VisualOptions | None = None) -> dict[str, str]:
    """Greedy answers for `records` in their order; special tokens removed, whitespace stripped.

    `options` are the input options the model was trained with (default: the records' own K frames)."""
    model.eval()
    device = next(model.parameters()).device
    encoder = VisualEncoder(processor, options or VisualOptions(max_frames, max_pixels))
    encoder.prepare(records)
    out: dict[str, str] = {}
    for begin in tqdm(range(0, len(records), batch_size), desc="generate", dynamic_ncols=True):
        chunk = records[begin:begin + batch_size]
        batch = prompt_batch(encoder, chunk).to(device)
        ids = model.generate(**batch, max_new_tokens=max_new_tokens, do_sample=False,
                             pad_token_id=processor.tokenizer.pad_token_id)
        new = ids[:, batch["input_ids"].shape[1]:]  # (B, new tokens): prompts are left-padded to one length
        texts = processor.tokenizer.batch_decode(new, skip_special_tokens=True)
        out.update({r.id: t.strip() for r, t in zip(chunk, texts)})
    return out


def evaluate(model_dir: str | Path, qa_files: Sequence[str | Path], out_dir: str | Path, split: str = "eval",
             source: str = "all", truth: Mapping[str, str | float] | None = None, batch_size: int = 8,
             max_new_tokens: int = 32, max_frames: int | None = None, max_pixels: int | None = None,
             device: str | None = None) -> dict[str, Any]:
    """Generate on the selected records, write OUT/predictions.jsonl and OUT/metrics.json; returns the metrics.

    max_frames / max_pixels default to the values the model was trained with (star_vlm_meta.json), else 2 / 128².
    """
    from star_vlm.models.loading import load_model, set_determinism
    from star_vlm.models.processor import set_pixel_budget

    model_dir, out = Path(model_dir), Path(out_dir)
    set_determinism(_trained_threads(model_dir))
    dev = torch.device(device or ("cuda" if torch.cuda.is_available() else "cpu"))
    model, processor = load_model(model_dir, dev)
    trained = _trained_data_settings(model_dir)
    frames = max_frames or trained.get("max_frames", 2)
    pixels = max_pixels or trained.get("max_pixels", 128 * 128)
    set_pixel_budget(processor, min(trained.get("min_pixels", 32 * 32), pixels), pixels)
    records = select_split(read_qa_files(list(qa_files)), split, source)
    options = dataclasses.replace(VisualOptions.of(trained), max_frames=frames, max_pixels=pixels)
    predictions = generate(model, processor, records, batch_size, max_new_tokens, options=options)
    out.mkdir(parents=True, exist_ok=True)
    write_predictions(out / "predictions.jsonl", predictions)
    metrics = score(records, predictions, truth)
    metrics["eval"] = {"model": str(model_dir), "qa_files": [str(q) for q in qa_files], "split": split,
                       "source": source, "max_frames": frames, "max_pixels": pixels,
                       "max_new_tokens": max_new_tokens, "inputs": dataclasses.asdict(options)}
    write_json(out / "metrics.json", metrics)
    return metrics


def _trained_threads(model_dir: Path) -> int:
    meta = model_dir / "star_vlm_meta.json"
    if not meta.is_file():
        return 2
    return int(json.loads(meta.read_text(encoding="utf-8")).get("train_config", {}).get("torch_threads", 2))


def _trained_data_settings(model_dir: Path) -> dict[str, Any]:
    meta = model_dir / "star_vlm_meta.json"
    if not meta.is_file():
        return {}
    return json.loads(meta.read_text(encoding="utf-8")).get("train_config", {}).get("data", {})
