import json

import pytest
import torch
import yaml
from safetensors.torch import load_file

from star_vlm.cli import main as cli
from star_vlm.errors import StarVLMError
from star_vlm.evaluate.synthetic import write_synthetic_qa
from star_vlm.train import lr_factor, train
from star_vlm.train_config import TrainConfig, load_train_config

TINY = dict(vocab_size=400, hidden_size=64, intermediate_size=128, num_hidden_layers=2, num_attention_heads=4,
            num_key_value_heads=2, head_dim=16, vision_depth=1, vision_hidden_size=32,
            vision_intermediate_size=64, vision_num_heads=2)


def config(qa, out, **optim):
    return TrainConfig.model_validate(dict(
        output_dir=str(out), model=dict(tiny=TINY),
        data=dict(qa_files=[str(qa)], sources=["radar", "anno", "ego"],
                  mixture=dict(motion=1, radial_velocity=1, ego_velocity=1), min_pixels=1024, max_pixels=64 * 64),
        optim=dict(dict(max_steps=12, batch_size=4, warmup_steps=2, lr=3e-3), **optim),
        save_every_steps=4, log_every_steps=1, keep_checkpoints=3))


@pytest.fixture(scope="module")
def qa(tmp_path_factory):
    return write_synthetic_qa(tmp_path_factory.mktemp("qa"), n=12, seed=0, size=(64, 48))


def log(out):
    return [json.loads(line) for line in (out / "train_log.jsonl").read_text().splitlines()]


def test_training_lowers_the_answer_loss(qa, tmp_path):
    final = train(config(qa, tmp_path / "run", grad_accum_steps=2))
    losses = [row["loss"] for row in log(tmp_path / "run")]
    assert len(losses) == 12
    assert sum(losses[-3:]) / 3 < 0.7 * sum(losses[:3]) / 3
    meta = json.loads((final / "star_vlm_meta.json").read_text())
    assert meta["seed"] == 0 and meta["train_config"]["optim"]["grad_accum_steps"] == 2


def test_resume_reproduces_an_uninterrupted_run(qa, tmp_path):
    full = train(config(qa, tmp_path / "full"))
    part = tmp_path / "part"
    train(config(qa, part))
    for name in ("final", "checkpoint-12", "checkpoint-8"):  # as if stopped after step 4's checkpoint
        if (part / name).exists():
            import shutil
            shutil.rmtree(part / name)
    (part / "train_log.jsonl").unlink()
    resumed = train(config(qa, part))
    assert [row["step"] for row in log(part)][0] == 5
    a, b = load_file(full / "model.safetensors"), load_file(resumed / "model.safetensors")
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_lr_schedule_closed_form(qa, tmp_path):
    cfg = config(qa, tmp_path, max_steps=102, warmup_steps=2)
    assert lr_factor(0, cfg) == pytest.approx(0.5) and lr_factor(1, cfg) == pytest.approx(1.0)
    assert lr_factor(52, cfg) == pytest.approx(0.1 + 0.9 * 0.5)  # half way through the cosine
    assert lr_factor(102, cfg) == pytest.approx(0.1)


def test_missing_task_records_is_an_error(qa, tmp_path):
    cfg = config(qa, tmp_path)
    bad = cfg.model_copy(update={"data": cfg.data.model_copy(update={"sources": ("radar",)})})
    with pytest.raises(StarVLMError, match="ego_velocity"):
        train(bad)


def test_train_then_eval_commands(qa, tmp_path):
    cfg_path = tmp_path / "cfg.yaml"
    cfg_path.write_text(yaml.safe_dump(config(qa, tmp_path / "run", max_steps=3).model_dump(mode="json")))
    assert load_train_config(cfg_path, ["optim.max_steps=2"]).optim.max_steps == 2
    assert cli(["train", "--config", str(cfg_path), "--set", "optim.max_steps=2"]) == 0
    out = tmp_path / "eval"
    assert cli(["eval", "--model", str(tmp_path / "run" / "final"), "--qa", str(qa), "--out", str(out),
                "--split", "all", "--max-new-tokens", "4"]) == 0
    preds = [json.loads(line) for line in (out / "predictions.jsonl").read_text().splitlines()]
    assert len(preds) == 12 and set(preds[0]) == {"id", "prediction"}
    assert json.loads((out / "metrics.json").read_text())["counts"]["records"] == 12


def test_balance_motion_draws_both_classes_equally():
    from star_vlm.evaluate.records import QARecord
    from star_vlm.train import sample_sequence
    from star_vlm.train_config import TrainConfig

    def rec(i, label):
        return QARecord(f"r{i}", "motion", "radar", "train", label, "<image>q", "a", ("x.jpg",), (1, 1), 5.0)

    pools = {"motion": [rec(i, "moving" if i < 10 else "static") for i in range(100)]}  # 10 % moving
    cfg = TrainConfig.model_validate({"data": {"qa_files": ["unused.jsonl"], "mixture": {"motion": 1.0, "radial_velocity": 0.0}}})
    plain = sum(r.label == "moving" for r in sample_sequence(pools, cfg, 4000)) / 4000
    balanced_cfg = cfg.model_copy(update={"data": cfg.data.model_copy(update={"balance_motion": True})})
    balanced = sum(r.label == "moving" for r in sample_sequence(pools, balanced_cfg, 4000)) / 4000
    assert abs(plain - 0.1) < 0.02
    assert abs(balanced - 0.5) < 0.03
