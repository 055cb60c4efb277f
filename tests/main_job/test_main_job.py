"""The main job end to end on a very small setting: every step runs and the report holds every method's row."""
import json

import pytest

from star_vlm.main_job import load_run_config, run_main_job
from typedyaml import ConfigError


def test_main_job_small(tmp_path):
    cfg = load_run_config(overrides=[
        "sim.scenes=2", "sim.scene_seconds=3.0",
        "bench.overrides=[frames.count=2, frames.stride=2, split.eval_fraction=0.5]",
        "train.overrides=[optim.max_steps=3, optim.batch_size=2, optim.warmup_steps=1, save_every_steps=3]",
        "eval.max_records_per_group=4",
    ])
    report = run_main_job(tmp_path / "out", cfg)
    text = report.read_text()
    for title in ("Tiny Qwen3-VL", "Prior", "Optical flow", "Oracle"):
        assert title in text
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    oracle = results["metrics"]["oracle"]["truth"]["radar"]
    assert oracle["motion"]["accuracy"] == 1.0 and oracle["radial_velocity"]["mae_mps"] < 0.006  # two-decimal answers
    assert (tmp_path / "out" / "figures" / "radial_velocity_scatter.png").stat().st_size > 0


def test_run_config_rejects_unknown_keys():
    with pytest.raises(ConfigError, match="unknown key 'eval.max_record'"):
        load_run_config(overrides=["eval.max_record=3"])
