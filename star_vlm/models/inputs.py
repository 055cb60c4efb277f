"""QA records -> Qwen chat messages, frames and model batches: training batches with answer-only labels, and
left-padded prompt batches for generation.

Answer mask: labels are -100 everywhere except the assistant answer and its closing <|im_end|>, found after the
last "<|im_start|>assistant\\n" header of each row, so it works with any Qwen tokenizer (tiny or real).
"""
from __future__ import annotations

from typing import Sequence

import torch
from PIL import Image

from star_vlm.errors import StarVLMError
from star_vlm.evaluate.records import IMAGE_PLACEHOLDER, QARecord

IGNORE_INDEX = -100
ASSISTANT_HEADER = "<|im_start|>assistant\n"
END_TOKEN = "<|im_end|>"


def frames_of(record: QARecord, max_frames: int) -> tuple[str, ...]:
    """The last `max_frames` frame paths (the keyframe with the arrow is always last)."""
    return record.images[-max_frames:]


def to_messages(record: QARecord, max_frames: int, with_answer: bool) -> list[dict]:
    """Qwen chat messages: one {"type": "image"} per kept frame, then the question text (and the answer)."""
    parts = record.question.split(IMAGE_PLACEHOLDER)
    text = "".join(parts[1:]) if len(parts) > 1 else parts[0]
    n_frames = len(frames_of(record, max_frames))
    content = [{"type": "image"} for _ in range(n_frames)] + [{"type": "text", "text": parts[0] + text}]
    messages = [{"role": "user", "content": content}]
    if with_answer:
        messages.append({"role": "assistant", "content": [{"type": "text", "text": record.answer}]})
    return messages


def load_frames(record: QARecord, max_frames: int, max_pixels: int) -> list[Image.Image]:
    """RGB frames; JPEG decoding is reduced (PIL draft) to about the pixel budget before the processor resizes."""
    frames = []
    for path in frames_of(record, max_frames):
        try:
            img = Image.open(path)
            if img.format == "JPEG":
                scale = (img.width * img.height / max_pixels) ** 0.5
                img.draft("RGB", (max(1, int(img.width / scale)), max(1, int(img.height / scale))))
            frames.append(img.convert("RGB"))
        except OSError as exc:
            raise StarVLMError(f"record {record.id!r}: cannot read image {path}: {exc}") from None
    return frames


def _encode(processor, records: Sequence[QARecord], max_frames: int, max_pixels: int, with_answer: bool,
            padding_side: str) -> dict:
    texts = [processor.apply_chat_template(to_messages(r, max_frames, with_answer), tokenize=False,
                                           add_generation_prompt=not with_answer) for r in records]
    images = [img for r in records for img in load_frames(r, max_frames, max_pixels)]
    processor.tokenizer.padding_side = padding_side
    return processor(text=texts, images=images, return_tensors="pt", padding=True)


def answer_labels(input_ids: torch.Tensor, attention_mask: torch.Tensor, tokenizer) -> torch.Tensor:
    """(B, T) labels: input ids on the answer + <|im_end|> of the last assistant turn, IGNORE_INDEX elsewhere."""
    header = tokenizer(ASSISTANT_HEADER, add_special_tokens=False)["input_ids"]
    end_id = tokenizer.convert_tokens_to_ids(END_TOKEN)
    labels = torch.full_like(input_ids, IGNORE_INDEX)
    for row in range(input_ids.shape[0]):
        ids = input_ids[row][attention_mask[row].bool()].tolist()
        offset = int(attention_mask[row].bool().nonzero()[0])  # left padding shifts the row
        starts = [i for i in range(len(ids) - len(header) + 1) if ids[i:i + len(header)] == header]
        if not starts:
            raise StarVLMError("training batch: no assistant header found in a tokenised row")
        begin = starts[-1] + len(header)
        end = ids.index(end_id, begin) + 1 if end_id in ids[begin:] else len(ids)
        labels[row, offset + begin:offset + end] = input_ids[row, offset + begin:offset + end]
    return labels


def train_batch(processor, records: Sequence[QARecord], max_frames: int, max_pixels: int) -> dict:
    """Right-padded model inputs with answer-only `labels`."""
    batch = _encode(processor, records, max_frames, max_pixels, with_answer=True, padding_side="right")
    batch["labels"] = answer_labels(batch["input_ids"], batch["attention_mask"], processor.tokenizer)
    return batch


def prompt_batch(processor, records: Sequence[QARecord], max_frames: int, max_pixels: int) -> dict:
    """Left-padded prompts ending with the assistant header, for batched generation."""
    return _encode(processor, records, max_frames, max_pixels, with_answer=False, padding_side="left")
