"""Model batches from QA records (visual items by `star_vlm.models.visual.VisualEncoder`): training batches with
answer-only labels, and left-padded prompt batches for generation.

Answer mask: labels are -100 everywhere except the assistant answer and its closing <|im_end|>, found after the
last "<|im_start|>assistant\\n" header of each row, so it works with any Qwen tokenizer (tiny or real).
"""
from __future__ import annotations

from typing import Sequence

import torch

from star_vlm.errors import StarVLMError
from star_vlm.evaluate.records import QARecord
from star_vlm.models.visual import VisualEncoder

IGNORE_INDEX = -100
ASSISTANT_HEADER = "<|im_start|>assistant\n"
END_TOKEN = "<|im_end|>"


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


def train_batch(encoder: VisualEncoder, records: Sequence[QARecord]) -> dict:
    """Right-padded model inputs with answer-only `labels`."""
    batch = encoder.encode(records, with_answer=True, padding_side="right")
    batch["labels"] = answer_labels(batch["input_ids"], batch["attention_mask"], encoder.processor.tokenizer)
    return batch


def prompt_batch(encoder: VisualEncoder, records: Sequence[QARecord]) -> dict:
    """Left-padded prompts ending with the assistant header, for batched generation."""
    return encoder.encode(records, with_answer=False, padding_side="left")
