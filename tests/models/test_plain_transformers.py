"""A checkpoint the project writes opens with plain transformers, in a process that never imported star_vlm:
AutoProcessor returns the full processor (image processor + tokenizer + chat template), and TRL's SFTTrainer
trains on the QA file as written."""
import json
import os
import subprocess
import sys

import pytest

from star_vlm.evaluate.records import read_qa
from star_vlm.evaluate.synthetic import write_synthetic_qa
from star_vlm.models import TinyModelConfig, build_tiny, save_model

SMALL = TinyModelConfig(vocab_size=400, hidden_size=64, intermediate_size=128, num_hidden_layers=2,
                        num_attention_heads=4, num_key_value_heads=2, head_dim=16, vision_depth=1,
                        vision_hidden_size=32, vision_intermediate_size=64, vision_num_heads=2)

CHILD = r"""
import json, sys
from transformers import AutoModelForImageTextToText, AutoProcessor
ckpt, qa, out = sys.argv[1:4]
processor = AutoProcessor.from_pretrained(ckpt, trust_remote_code=True)
report = {"class": type(processor).__name__, "image_processor": type(processor.image_processor).__name__,
          "has_template": bool(processor.chat_template)}
if sys.argv[4] == "processor":
    report["star_vlm_imported"] = any(m == "star_vlm" or m.startswith("star_vlm.") for m in sys.modules)
    print("REPORT " + json.dumps(report))
    sys.exit(0)
from datasets import load_dataset
from trl import SFTConfig, SFTTrainer
model = AutoModelForImageTextToText.from_pretrained(ckpt)
dataset = load_dataset("json", data_files=qa, split="train").select_columns(["messages", "images"])
args = SFTConfig(output_dir=out, max_steps=1, per_device_train_batch_size=2, report_to=[], save_strategy="no",
                 logging_steps=1, use_cpu=True, dataloader_num_workers=0)
trainer = SFTTrainer(model=model, args=args, train_dataset=dataset, processing_class=processor)
result = trainer.train()
report["trl_loss"] = float(result.training_loss)
report["star_vlm_imported"] = any(m == "star_vlm" or m.startswith("star_vlm.") for m in sys.modules)
print("REPORT " + json.dumps(report))
"""


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("plain")
    qa = write_synthetic_qa(tmp / "qa", n=4, seed=0, size=(64, 48))
    records = read_qa(qa)
    model, processor = build_tiny([r.question + " " + r.answer for r in records], SMALL, 0, 1024, 64 * 64)
    return save_model(model, processor, tmp / "final", {}), qa


def child(ckpt, qa, mode: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run([sys.executable, "-c", CHILD, str(ckpt), str(qa), str(ckpt.parent / "trl"), mode],
                          cwd=qa.parent, env=env, capture_output=True, text=True, timeout=600)
    lines = [line for line in done.stdout.splitlines() if line.startswith("REPORT ")]
    assert done.returncode == 0 and lines, done.stderr[-3000:]
    report = json.loads(lines[0][len("REPORT "):])
    assert report["class"] == "StarQwen3VLProcessor" and report["image_processor"].startswith("Qwen2VLImageProcessor")
    assert report["has_template"] and not report["star_vlm_imported"]
    return report


def test_auto_processor_without_star_vlm(checkpoint):
    child(*checkpoint, "processor")


@pytest.mark.slow
def test_trl_trains_on_the_qa_file_without_star_vlm(checkpoint):
    assert child(*checkpoint, "trl")["trl_loss"] > 0
