"""The main job: simulate a small dataset, build STAR-Bench on it, audit it, train the tiny Qwen3-VL, evaluate it and
the baselines with one scorer, and write OUT/report.md.

Layout of OUT: data/ (the simulated nuScenes dataroot), bench/ (QA records + images), audit/, model/ (training
output; model/final is the checkpoint), eval/<method>/ (predictions.jsonl + metrics.json), report.md, figures/.
The simulator is run as a program (`python -m simradar.cli generate`): star_vlm never imports simradar.
"""
from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pydantic

from star_vlm.config import load_bench_config
from star_vlm.errors import StarVLMError
from star_vlm.jsonio import write_json, write_text_atomic
from typedyaml import StrictModel, load_config

DEFAULT_RUN_CONFIG = Path(__file__).resolve().parent.parent / "configs" / "run" / "default.yaml"
QA_NAMES = ("qa_radar.jsonl", "qa_anno.jsonl", "qa_ego.jsonl")


class SimStep(StrictModel):
    config: str = "configs/sim/highway.yaml"
    scenes: int = pydantic.Field(8, gt=0)
    scene_seconds: float = pydantic.Field(12.0, gt=0)
    seed: int = 0
    overrides: tuple[str, ...] = ()


class BenchStep(StrictModel):
    config: str = "configs/bench/default.yaml"
    overrides: tuple[str, ...] = ()


class TrainStep(StrictModel):
    config: str = "configs/train/tiny_cpu.yaml"
    overrides: tuple[str, ...] = ()


class EvalStep(StrictModel):
    batch_size: int = pydantic.Field(16, gt=0)
    # Held-out records scored per (source, task), drawn with `seed` (0 = all): keeps CPU generation in budget.
    max_records_per_group: int = pydantic.Field(300, ge=0)
    seed: int = 0
    flow_camera_height_m: float = pydantic.Field(1.51, gt=0)


class RunConfig(StrictModel):
    sim: SimStep = SimStep()
    bench: BenchStep = BenchStep()
    train: TrainStep = TrainStep()
    eval: EvalStep = EvalStep()


def load_run_config(path: str | Path = DEFAULT_RUN_CONFIG, overrides: list[str] | None = None) -> RunConfig:
    return load_config(RunConfig, path, overrides)


def _resolve(path: str) -> Path:
    """Config paths are relative to the repository root (where configs/ lives), else the working directory."""
    p = Path(path)
    root_relative = DEFAULT_RUN_CONFIG.parent.parent.parent / p
    return p if p.is_absolute() or p.exists() else root_relative


def _step(name: str, log: dict, fn, *args, **kwargs):
    print(f"[star-vlm run] {name} ...", flush=True)
    start = time.perf_counter()
    result = fn(*args, **kwargs)
    log[name] = round(time.perf_counter() - start, 1)
    print(f"[star-vlm run] {name} done in {log[name]:.1f} s", flush=True)
    return result


def simulate(cfg: SimStep, data_dir: Path) -> None:
    """Run `simradar generate` as a program (resumable: an interrupted run continues where it stopped)."""
    cmd = [sys.executable, "-m", "simradar.cli", "generate", "--config", str(_resolve(cfg.config)),
           "--out", str(data_dir), "--scenes", str(cfg.scenes), "--seconds", str(cfg.scene_seconds),
           "--seed", str(cfg.seed)]
    for item in cfg.overrides:
        cmd += ["--set", item]
    if (data_dir / ".simradar").exists():
        cmd.append("--resume")
    done = subprocess.run(cmd, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise StarVLMError(f"simradar generate failed (exit {done.returncode}): {done.stderr.strip()[-2000:]}")


def eval_subset(bench: Path, cfg: EvalStep) -> Path:
    """Write bench/qa_eval_subset.jsonl: the held-out records, at most `max_records_per_group` per (source, task),
    drawn with a seeded generator; the lines are copied unchanged (image paths stay valid)."""
    groups: dict[tuple[str, str], list[str]] = {}
    for name in QA_NAMES:
        for line in (bench / name).read_text(encoding="utf-8").splitlines():
            record = json.loads(line)
            if record["split"] == "eval":
                groups.setdefault((record["source"], record["task"]), []).append(line)
    rng = np.random.default_rng(cfg.seed)
    keep: list[str] = []
    for key in sorted(groups):
        lines = groups[key]
        if 0 < cfg.max_records_per_group < len(lines):
            lines = [lines[i] for i in sorted(rng.choice(len(lines), cfg.max_records_per_group, replace=False))]
        keep += lines
    if not keep:
        raise StarVLMError(f"{bench}: no held-out (split 'eval') QA records")
    path = bench / "qa_eval_subset.jsonl"
    return write_text_atomic(path, "".join(line + "\n" for line in keep))


def run_main_job(out: str | Path, cfg: RunConfig = RunConfig()) -> Path:
    """Run every step into OUT and return the path of OUT/report.md."""
    from star_vlm.audit.run import run_audit
    from star_vlm.audit.truth import truth_for_qa_records
    from star_vlm.baselines.predict import flow_predictions, oracle_predictions, prior_predictions
    from star_vlm.evaluate.generate import evaluate
    from star_vlm.evaluate.metrics import score
    from star_vlm.evaluate.records import read_qa_files, select_split, write_predictions
    from star_vlm.qa.build import build_bench
    from star_vlm.report import write_report
    from star_vlm.train import train
    from star_vlm.train_config import load_train_config

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data, bench, version = out / "data", out / "bench", "v1.0-sim"
    timings: dict[str, float] = {}
    _step("simulate", timings, simulate, cfg.sim, data)
    bench_cfg = load_bench_config(_resolve(cfg.bench.config), list(cfg.bench.overrides))
    _step("bench", timings, build_bench, data, version, bench, bench_cfg, overwrite=True)
    audit = _step("audit", timings, run_audit, data, version, out / "audit", bench_cfg)

    qa_files = [bench / name for name in QA_NAMES]
    records = read_qa_files(qa_files)
    truth = truth_for_qa_records(data, version, [dataclasses.asdict(r) for r in records])
    write_json(out / "truth.json", truth, indent=None)
    train_records = select_split(records, "train", "all")
    eval_file = eval_subset(bench, cfg.eval)
    eval_records = read_qa_files([eval_file])

    train_cfg = load_train_config(
        _resolve(cfg.train.config),
        [f"output_dir={out / 'model'}", f"data.qa_files=[{bench / 'qa_radar.jsonl'}, {bench / 'qa_ego.jsonl'}]",
         *cfg.train.overrides])
    model_dir = _step("train", timings, train, train_cfg)

    metrics = {"tiny_vlm": _step("eval tiny_vlm", timings, evaluate, model_dir, [eval_file], out / "eval" / "tiny_vlm",
                                 split="eval", truth=truth, batch_size=cfg.eval.batch_size)}
    baselines = {
        "prior": lambda: prior_predictions(train_records, eval_records),
        "flow": lambda: flow_predictions(eval_records, cfg.eval.flow_camera_height_m),
        "oracle": lambda: oracle_predictions(eval_records, truth),
    }
    for name, predict in baselines.items():
        predictions = _step(f"baseline {name}", timings, predict)
        method_dir = out / "eval" / name
        method_dir.mkdir(parents=True, exist_ok=True)
        write_predictions(method_dir / "predictions.jsonl", predictions)
        metrics[name] = score(eval_records, predictions, truth, allow_missing=(name == "oracle"))
        write_json(method_dir / "metrics.json", metrics[name])
    return write_report(out, eval_records, metrics, audit, timings, cfg)
