"""The main job: simulate small highway and urban datasets, run the STAR-Bench pipeline once over each (the QA
writer and the audit both consume that one `PipelineRun`), train the tiny Qwen3-VL on the QA of both, evaluate it
and the baselines with one scorer against labels and truth, and write OUT/report.md.

Layout of OUT: data/<domain>/ (simulated nuScenes dataroots), bench/<domain>/ (QA records + images),
audit/<domain>/, model/ (training output; model/final is the checkpoint), eval/<method>/ (predictions.jsonl +
metrics.json), truth.json, report.md, figures/, runs.jsonl (one line per run of the job: start time, step
timings, machine load).

Rerunning into the same OUT: the simulation continues where it stopped (finished scenes are kept); the pipeline,
bench, audit, evaluation and report are recomputed (a few seconds each); training resumes from the newest
checkpoint of model/ when model/train_config.json equals this run's config, and is skipped when model/final of that
config is complete (same config + seed = same weights), else model/ is trained afresh. Every run appends its
timings to runs.jsonl; the report lists them all.

The simulator is run as a program (`python -m simradar.cli generate`): star_vlm never imports simradar.
"""
from __future__ import annotations

import dataclasses
import datetime
import json
import os
import shutil
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pydantic

from star_vlm.config import load_bench_config
from star_vlm.errors import StarVLMError
from star_vlm.jsonio import write_json, write_text_atomic
from star_vlm.qa.records import QA_FILES
from typedyaml import StrictModel, load_config

DEFAULT_RUN_CONFIG = Path(__file__).resolve().parent.parent / "configs" / "run" / "default.yaml"
QA_NAMES = tuple(QA_FILES.values())  # the three bench files, in the bench's source order
VERSION = "v1.0-sim"


class SimStep(StrictModel):
    name: str = pydantic.Field("highway", pattern=r"^[a-z0-9_]+$")  # the domain: folder name and report label
    config: str = "configs/sim/highway.yaml"
    scenes: int = pydantic.Field(8, gt=0)
    scene_seconds: float = pydantic.Field(12.0, gt=0)
    seed: int = 0
    workers: int = pydantic.Field(1, ge=1)  # scenes simulated at once (simradar generate --workers)
    overrides: tuple[str, ...] = ()


class BenchStep(StrictModel):
    config: str = "configs/bench/default.yaml"
    overrides: tuple[str, ...] = ()


class TrainStep(StrictModel):
    config: str = "configs/train/tiny_cpu.yaml"
    overrides: tuple[str, ...] = ()


class EvalStep(StrictModel):
    batch_size: int = pydantic.Field(16, gt=0)
    # Held-out records scored per (domain, source, task), drawn with `seed` (0 = all): keeps CPU generation in budget.
    max_records_per_group: int = pydantic.Field(300, ge=0)
    seed: int = 0
    flow_camera_height_m: float = pydantic.Field(1.51, gt=0)


class RunConfig(StrictModel):
    sim: tuple[SimStep, ...] = (SimStep(),)
    bench: BenchStep = BenchStep()
    train: TrainStep = TrainStep()
    eval: EvalStep = EvalStep()

    @pydantic.model_validator(mode="after")
    def _check(self) -> "RunConfig":
        names, seeds = [s.name for s in self.sim], [s.seed for s in self.sim]
        if not names:
            raise ValueError("sim: at least one dataset")
        if len(set(names)) != len(names):
            raise ValueError(f"sim: dataset names must be unique, got {names}")
        if len(set(seeds)) != len(seeds):  # simradar draws the tokens, and so the QA ids, from the seed
            raise ValueError(f"sim: each dataset needs its own seed (tokens are drawn from it), got {seeds}")
        return self


def load_run_config(path: str | Path = DEFAULT_RUN_CONFIG, overrides: list[str] | None = None) -> RunConfig:
    return load_config(RunConfig, path, overrides)


def _resolve(path: str) -> Path:
    """Config paths are relative to the repository root (where configs/ lives), else the working directory."""
    p = Path(path)
    root_relative = DEFAULT_RUN_CONFIG.parent.parent.parent / p
    return p if p.is_absolute() or p.exists() else root_relative


def _say(text: str) -> None:
    print(f"[star-vlm run] {text}", flush=True)


def _step(name: str, log: dict, fn, *args, **kwargs):
    _say(f"{name} ...")
    start = time.perf_counter()
    result = fn(*args, **kwargs)
    log[name] = round(time.perf_counter() - start, 1)
    _say(f"{name} done in {log[name]:.1f} s")
    return result


def simulate(cfg: SimStep, data_dir: Path) -> None:
    """Run `simradar generate` as a program, its progress bar on this terminal (resumable: an interrupted run
    continues where it stopped)."""
    cmd = [sys.executable, "-m", "simradar.cli", "generate", "--config", str(_resolve(cfg.config)),
           "--out", str(data_dir), "--scenes", str(cfg.scenes), "--seconds", str(cfg.scene_seconds),
           "--seed", str(cfg.seed), "--workers", str(cfg.workers)]
    for item in cfg.overrides:
        cmd += ["--set", item]
    if (data_dir / ".simradar").exists():
        cmd.append("--resume")
    done = subprocess.run(cmd)
    if done.returncode != 0:
        raise StarVLMError(f"simradar generate --config {cfg.config} failed (exit {done.returncode}); "
                           "its message is above")


def pipeline_and_bench(data: Path, bench: Path, bench_cfg) -> tuple[object, dict, object]:
    """Run the pipeline once and write the bench from it; skipped samples are reported in one line. Returns the
    run, the bench summary and the lidar source that keeps the sweeps a configured lidar filter read (the audit
    reuses them)."""
    from star_vlm.audit.shared_lidar import SharedLidarSource
    from star_vlm.data.tables import open_nuscenes
    from star_vlm.pipeline_run import run_pipeline
    from star_vlm.qa.build import SkippedSampleWarning, build_bench

    nusc = open_nuscenes(data, VERSION)
    lidar = SharedLidarSource(nusc)
    run = run_pipeline(data, VERSION, bench_cfg, nusc=nusc, lidar=lidar)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SkippedSampleWarning)
        summary = build_bench(data, VERSION, bench, bench_cfg, overwrite=True, progress=False, run=run)
    skipped = [w for w in caught if issubclass(w.category, SkippedSampleWarning)]
    for w in caught:
        if not issubclass(w.category, SkippedSampleWarning):
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    if skipped:
        _say(f"bench {bench.name}: {len(skipped)} samples skipped (e.g. {skipped[0].message}); "
             f"all listed in {bench / 'bench_summary.json'}")
    return run, summary, lidar


def audit(data: Path, out: Path, bench_cfg, run, lidar) -> dict:
    """The audit of the dataset, from the same PipelineRun (and lidar sweeps) as the bench."""
    from star_vlm.audit.run import run_audit

    return run_audit(data, VERSION, out, bench_cfg, overwrite=True, run=run, lidar=lidar)


def eval_subset(records, out: Path, cfg: EvalStep) -> Path:
    """OUT/qa_eval_subset.jsonl: the held-out records, at most `max_records_per_group` per (domain, source, task),
    drawn with a seeded generator; image paths written relative to OUT."""
    groups: dict[tuple[str, str, str], list] = {}
    for domain, record in records:
        if record.split == "eval":
            groups.setdefault((domain, record.source, record.task), []).append(record)
    rng = np.random.default_rng(cfg.seed)
    keep = []
    for key in sorted(groups):
        group = groups[key]
        if 0 < cfg.max_records_per_group < len(group):
            group = [group[i] for i in sorted(rng.choice(len(group), cfg.max_records_per_group, replace=False))]
        keep += group
    if not keep:
        raise StarVLMError(f"{out}: no held-out (split 'eval') QA records")
    return write_text_atomic(out / "qa_eval_subset.jsonl", "".join(r.to_json(out) + "\n" for r in keep))


def _prepare_model_dir(model_dir: Path, train_cfg) -> str:
    """'reuse' (model/final of this config is complete), 'resume' (same config, unfinished) or 'fresh'."""
    wanted = train_cfg.model_dump(mode="json")
    meta = model_dir / "final" / "star_vlm_meta.json"
    if meta.is_file() and json.loads(meta.read_text()).get("train_config") == wanted:
        return "reuse"
    saved = model_dir / "train_config.json"
    if saved.is_file() and json.loads(saved.read_text()) == wanted:
        return "resume"
    if model_dir.exists():
        shutil.rmtree(model_dir)
    return "fresh"


def _load() -> list[float]:
    return [round(v, 2) for v in os.getloadavg()]


def run_main_job(out: str | Path, cfg: RunConfig = RunConfig()) -> Path:
    """Run every step into OUT and return the path of OUT/report.md."""
    from star_vlm.audit.truth import truth_for_qa_records
    from star_vlm.baselines.predict import flow_predictions, oracle_predictions, prior_predictions
    from star_vlm.evaluate.generate import evaluate
    from star_vlm.evaluate.metrics import score
    from star_vlm.evaluate.records import read_qa_files, write_predictions
    from star_vlm.report import write_report
    from star_vlm.train import train
    from star_vlm.train_config import load_train_config

    t_start = time.perf_counter()
    out = Path(out)
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    load_start = _load()
    if (out / "runs.jsonl").is_file():
        _say(f"{out} holds an earlier run: finished simulated scenes are kept, training is reused or resumed if "
             "its config is unchanged, everything else is recomputed; earlier timings stay in runs.jsonl")
    out.mkdir(parents=True, exist_ok=True)
    timings: dict[str, float] = {}
    bench_cfg = load_bench_config(_resolve(cfg.bench.config), list(cfg.bench.overrides))
    domains = [s.name for s in cfg.sim]
    audits, records, truth = {}, [], {}
    for sim in cfg.sim:
        data, bench = out / "data" / sim.name, out / "bench" / sim.name
        _step(f"simulate {sim.name}", timings, simulate, sim, data)
        run, _, lidar = _step(f"pipeline + bench {sim.name}", timings, pipeline_and_bench, data, bench, bench_cfg)
        audits[sim.name] = _step(f"audit {sim.name}", timings, audit, data, out / "audit" / sim.name, bench_cfg,
                                 run, lidar)
        domain_records = read_qa_files([bench / name for name in QA_NAMES])
        records += [(sim.name, r) for r in domain_records]
        truth |= truth_for_qa_records(data, VERSION, [dataclasses.asdict(r) for r in domain_records])
    write_json(out / "truth.json", truth, indent=None)
    domain_of = {r.id: d for d, r in records}
    train_records = [r for _, r in records if r.split == "train"]
    eval_file = eval_subset(records, out, cfg.eval)
    eval_records = read_qa_files([eval_file])

    qa_files = [str(out / "bench" / d / n) for d in domains for n in QA_NAMES]
    train_cfg = load_train_config(_resolve(cfg.train.config),
                                  [f"output_dir={out / 'model'}", f"data.qa_files=[{', '.join(qa_files)}]",
                                   *cfg.train.overrides])
    mode = _prepare_model_dir(out / "model", train_cfg)
    if mode == "reuse":
        _say("train: model/final of this config is complete, reused")
        model_dir = out / "model" / "final"
    else:
        _say(f"train: {'resuming from model/' if mode == 'resume' else 'from scratch'}")
        model_dir = _step("train", timings, train, train_cfg)

    metrics = {"tiny_vlm": _step("eval tiny_vlm", timings, evaluate, model_dir, [eval_file], out / "eval" / "tiny_vlm",
                                 split="eval", truth=truth, batch_size=cfg.eval.batch_size)}
    baselines = {
        "prior": lambda: prior_predictions(train_records, eval_records),
        "flow": lambda: flow_predictions(eval_records, cfg.eval.flow_camera_height_m, show_progress=False),
        "oracle": lambda: oracle_predictions(eval_records, truth),
    }
    for name, predict in baselines.items():
        predictions = _step(f"baseline {name}", timings, predict)
        method_dir = out / "eval" / name
        method_dir.mkdir(parents=True, exist_ok=True)
        write_predictions(method_dir / "predictions.jsonl", predictions)
        metrics[name] = score(eval_records, predictions, truth, allow_missing=(name == "oracle"))
        write_json(method_dir / "metrics.json", metrics[name])
    by_domain = {}
    for d in domains:
        subset = [r for r in eval_records if domain_of.get(r.id) == d]
        if subset:
            by_domain[d] = {name: score(subset, {k: v for k, v in _predictions(out, name).items()
                                                 if k in {r.id for r in subset}}, truth,
                                        allow_missing=(name == "oracle")) for name in metrics}
    run_log = {"started_utc": started, "timings_s": dict(timings), "training": mode,
               "load_avg_1_5_15_start": load_start, "load_avg_1_5_15_end": _load(), "cpu_count": os.cpu_count(),
               "total_s": round(time.perf_counter() - t_start, 1)}
    with (out / "runs.jsonl").open("a", encoding="utf-8") as fh:
        fh.write(json.dumps(run_log) + "\n")
    runs = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines() if line.strip()]
    return write_report(out, eval_records, metrics, by_domain, audits, runs, cfg, train_cfg)


def _predictions(out: Path, name: str) -> dict[str, str]:
    from star_vlm.evaluate.records import read_predictions

    return read_predictions(out / "eval" / name / "predictions.jsonl")
