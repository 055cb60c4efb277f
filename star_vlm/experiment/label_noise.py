"""`star-vlm experiment label-noise`: what the pipeline's label errors cost a model.

The same simulated scenes train the tiny Qwen3-VL twice per seed: once on the pipeline's labels (the paper's
occlusion filter and dyn_prop motion, the STAR-Bench files as written) and once on truth labels
(`truth_labels.truth_labelled`: truly visible radar points, exact radial velocity and motion). Both are scored
against truth on the same held-out records; the report gives each metric's mean and standard deviation over the
seeds and the paired gap (truth-trained minus pipeline-trained, per seed).

Input: a main-job output folder (`star-vlm run --out RUN`): RUN/data/<domain>/ and RUN/bench/<domain>/.
"""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any

import numpy as np
import pydantic

from star_vlm.errors import StarVLMError
from star_vlm.jsonio import write_json, write_text_atomic
from star_vlm.main_job import QA_NAMES, VERSION, TrainStep
from typedyaml import StrictModel, load_config

DEFAULT_CONFIG = Path(__file__).resolve().parents[2] / "configs" / "run" / "label_noise.yaml"
METRICS = (  # (name, path in metrics.json)
    ("radar motion accuracy", ("truth", "radar", "motion", "accuracy")),
    ("radar motion balanced accuracy", ("truth", "radar", "motion", "balanced_accuracy")),
    ("radar radial MAE (m/s)", ("truth", "radar", "radial_velocity", "mae_mps")),
    ("radar radial Spearman", ("truth", "radar", "radial_velocity", "spearman")),
    ("anno radial MAE (m/s)", ("truth", "anno", "radial_velocity", "mae_mps")),
    ("ego MAE (m/s)", ("truth", "ego", "ego_velocity", "mae_mps")),
)


class EvalPart(StrictModel):
    batch_size: int = pydantic.Field(32, gt=0)
    max_records_per_group: int = pydantic.Field(150, ge=0)
    seed: int = 0


class LabelNoiseConfig(StrictModel):
    run_dir: str = "runs/default"  # a main-job output folder
    seeds: tuple[int, ...] = (0, 1, 2)
    train: TrainStep = TrainStep()
    eval: EvalPart = EvalPart()

    @pydantic.model_validator(mode="after")
    def _check(self) -> "LabelNoiseConfig":
        if len(self.seeds) < 1 or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds must be distinct and at least one, got {list(self.seeds)}")
        return self


def load_label_noise_config(path: str | Path = DEFAULT_CONFIG, overrides: list[str] | None = None) -> LabelNoiseConfig:
    return load_config(LabelNoiseConfig, path, overrides)


def _get(m: dict, path: tuple[str, ...]) -> float | None:
    for key in path:
        if not isinstance(m, dict) or key not in m:
            return None
        m = m[key]
    return m if isinstance(m, (int, float)) else None


def write_truth_qa(run_dir: Path, domains: list[str], out: Path) -> list[str]:
    """OUT/qa_truth/<domain>/qa_*.jsonl: the training records of every domain with truth labels; returns the files."""
    from star_vlm.evaluate.records import read_qa
    from star_vlm.experiment.truth_labels import truth_labelled

    files = []
    for d in domains:
        target = out / "qa_truth" / d
        target.mkdir(parents=True, exist_ok=True)
        for name in QA_NAMES:
            records = [r for r in read_qa(run_dir / "bench" / d / name) if r.split == "train"]
            relabelled = truth_labelled(run_dir / "data" / d, VERSION, records)
            path = target / name
            write_text_atomic(path, "".join(r.to_json(target) + "\n" for r in relabelled))
            files.append(str(path))
    return files


def summarise(results: dict[str, dict[int, dict]]) -> dict[str, Any]:
    """Per metric: mean / std over seeds of each variant, and of the paired gap truth - pipeline."""
    out: dict[str, Any] = {}
    seeds = sorted(results["pipeline"])
    for name, path in METRICS:
        values = {v: np.array([np.nan if _get(results[v][s], path) is None else _get(results[v][s], path)
                               for s in seeds], dtype=float) for v in results}
        gap = values["truth"] - values["pipeline"]
        out[name] = {v: {"mean": float(np.nanmean(x)), "std": float(np.nanstd(x, ddof=1)) if len(x) > 1 else None,
                         "per_seed": x.tolist()} for v, x in values.items()}
        out[name]["gap_truth_minus_pipeline"] = {
            "mean": float(np.nanmean(gap)), "std": float(np.nanstd(gap, ddof=1)) if len(gap) > 1 else None,
            "per_seed": gap.tolist()}
    return out


def _report(summary: dict, cfg: LabelNoiseConfig, counts: dict, elapsed_s: float, load: list) -> str:
    def pm(d):
        if not np.isfinite(d["mean"]):
            return "N/A"
        return f"{d['mean']:.3f} ± {d['std']:.3f}" if d["std"] is not None else f"{d['mean']:.3f}"

    rows = ["| Metric (vs truth, held-out) | pipeline labels | truth labels | gap (truth - pipeline), paired |",
            "|---|---|---|---|"]
    for name, _ in METRICS:
        s = summary[name]
        rows.append(f"| {name} | {pm(s['pipeline'])} | {pm(s['truth'])} | {pm(s['gap_truth_minus_pipeline'])} |")
    return f"""# Label-noise experiment: pipeline labels vs truth labels

Scenes: `{cfg.run_dir}` (main-job output). The tiny Qwen3-VL (`{cfg.train.config}`, overrides
{list(cfg.train.overrides)}) is trained on the same training scenes twice per seed ({list(cfg.seeds)}): on the
pipeline's labels ({counts['pipeline']} training records: the paper's occlusion filter, dyn_prop motion, raw radar
velocity) and on truth labels ({counts['truth']} records: truly visible points only, exact radial velocity and
motion, exact anno and ego values). Both are scored against truth on the same {counts['eval']} held-out records.

Mean ± standard deviation over seeds (sample std, n = {len(cfg.seeds)}); the gap is computed per seed (same seed =
same initial weights and data order) and then averaged.

{chr(10).join(rows)}

A positive gap in accuracy, or a negative gap in MAE, is what the pipeline's label errors cost the model; a gap
within its spread is not resolved by this many seeds.

Time: {elapsed_s / 60:.1f} min; load average (1/5/15 min) at the end: {load}.
"""


def run_label_noise(out: str | Path, cfg: LabelNoiseConfig = LabelNoiseConfig()) -> Path:
    """Run the experiment into OUT; returns OUT/report.md."""
    import os

    from star_vlm.audit.truth import truth_for_qa_records
    from star_vlm.evaluate.generate import evaluate
    from star_vlm.evaluate.records import read_qa_files
    from star_vlm.main_job import EvalStep, _resolve, eval_subset
    from star_vlm.train import train
    from star_vlm.train_config import load_train_config

    t0 = time.perf_counter()
    out, run_dir = Path(out), Path(cfg.run_dir)
    domains = sorted(p.name for p in (run_dir / "bench").iterdir() if (p / "qa_radar.jsonl").is_file()) \
        if (run_dir / "bench").is_dir() else []
    if not domains:
        raise StarVLMError(f"{run_dir / 'bench'}: no <domain>/qa_radar.jsonl (run `star-vlm run --out {run_dir}` first)")
    out.mkdir(parents=True, exist_ok=True)
    pipeline_files = [str(run_dir / "bench" / d / n) for d in domains for n in QA_NAMES]
    truth_files = write_truth_qa(run_dir, domains, out)
    records = [(d, r) for d in domains for r in read_qa_files([run_dir / "bench" / d / n for n in QA_NAMES])]
    eval_file = eval_subset(records, out, EvalStep(max_records_per_group=cfg.eval.max_records_per_group,
                                                   seed=cfg.eval.seed))
    eval_records = read_qa_files([eval_file])
    domain_of = {r.id: d for d, r in records}
    truth: dict = {}
    for d in domains:
        mine = [dataclasses.asdict(r) for r in eval_records if domain_of[r.id] == d]
        truth |= truth_for_qa_records(run_dir / "data" / d, VERSION, mine)
    results: dict[str, dict[int, dict]] = {"pipeline": {}, "truth": {}}
    for variant, files in (("pipeline", pipeline_files), ("truth", truth_files)):
        for seed in cfg.seeds:
            model_out = out / "models" / f"{variant}-seed{seed}"
            print(f"[star-vlm experiment] train on {variant} labels, seed {seed} ...", flush=True)
            train_cfg = load_train_config(_resolve(cfg.train.config), [
                f"output_dir={model_out}", f"data.qa_files=[{', '.join(files)}]", f"seed={seed}",
                "save_every_steps=100000", *cfg.train.overrides])
            final = train(train_cfg)
            results[variant][seed] = evaluate(final, [eval_file], out / "eval" / f"{variant}-seed{seed}",
                                              split="eval", truth=truth, batch_size=cfg.eval.batch_size)
    summary = summarise(results)
    counts = {"pipeline": len([r for r in read_qa_files(pipeline_files) if r.split == "train"]),
              "truth": len(read_qa_files(truth_files)), "eval": len(eval_records)}
    load = [round(v, 2) for v in os.getloadavg()]
    write_json(out / "results.json", {"config": cfg.model_dump(mode="json"), "counts": counts, "summary": summary,
                                      "elapsed_s": time.perf_counter() - t0, "load_avg_end": load})
    return write_text_atomic(out / "report.md", _report(summary, cfg, counts, time.perf_counter() - t0, load))
