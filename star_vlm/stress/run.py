"""`run_stress`: one parameter swept, every point audited against truth (and optionally scored with a model).

Data-side parameters: each point regenerates the scenes with `simradar` (library call; same seed at every point,
so only the swept parameter differs). Pipeline-side parameters: the scenes are generated once (OUT/data/base) and
every point runs the pipeline on them with its bench-config override. Points run in parallel processes.
Output: OUT/stress.json, OUT/stress.md (table), OUT/<parameter>.png (curves), OUT/points/<i>/audit/ per point.
"""
from __future__ import annotations

import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from star_vlm.errors import StarVLMError
from star_vlm.jsonio import finite_or_none, write_json
from star_vlm.provenance import provenance
from star_vlm.stress.config import StressConfig
from star_vlm.stress.parameters import SweepParameter

STRESS_FILE = "stress.json"
TABLE_FILE = "stress.md"
POINT_METRICS = (
    ("filter.paper.precision", "filter P"), ("filter.paper.recall", "filter R"), ("filter.paper.f1", "filter F1"),
    ("radar_labels.radial_velocity_mae_mps", "radar v_r label MAE [m/s]"),
    ("radar_labels.motion.accuracy", "radar motion label acc."),
    ("anno_labels.radial_velocity_mae_mps", "anno v_r label MAE [m/s]"),
    ("anno_labels.motion.accuracy", "anno motion label acc."),
    ("projection.error_px_median", "projection error median [px]"),
    ("projection.error_px_p90", "projection error p90 [px]"),
    ("projection_true_calibration.error_px_median", "projection error vs true calibration, median [px]"),
    ("dataset.keyframes_audited_count", "keyframes"),
)


@dataclass(frozen=True)
class PointTask:
    """Everything one worker process needs for one sweep point (picklable)."""

    index: int
    value: float
    parameter: SweepParameter
    sim_config: str
    sim_overrides: tuple[str, ...]
    dataroot: str  # where the point's scenes are (generated here first for data-side parameters)
    version: str
    bench_config: str
    out: str
    model: str | None
    model_split: str


def generate_scenes(sim_config: str, overrides: list[str], root: Path) -> str:
    """Generate (deterministically, replacing an earlier run) and return the dataset version string."""
    from simradar.config import load_sim_config
    from simradar.generate import generate

    config = load_sim_config(sim_config, overrides)
    generate(config, root, overwrite=root.exists(), show_progress=False)
    return config.export.version


def run_point(task: PointTask) -> dict:
    """Audit (and optionally score a model on) one sweep point; returns its row."""
    from star_vlm.audit.run import run_audit
    from star_vlm.config import load_bench_config
    from star_vlm.stress.calibration_error import true_calibration_metrics

    out = Path(task.out)
    if task.parameter.side == "data":
        generate_scenes(task.sim_config, [*task.sim_overrides, task.parameter.override(task.value)],
                        Path(task.dataroot))
        cfg = load_bench_config(task.bench_config)
    else:
        cfg = load_bench_config(task.bench_config, [task.parameter.override(task.value)])
    report = run_audit(task.dataroot, task.version, out / "audit", cfg, overwrite=True)
    metrics = report["metrics"] | true_calibration_metrics(task.dataroot, task.version, cfg)
    row = {"index": task.index, "value": task.value, "dataroot": task.dataroot,
           "metrics": {name: metrics.get(name) for name, _ in POINT_METRICS}}
    if task.model:
        from star_vlm.evaluate.generate import evaluate
        from star_vlm.qa.build import build_bench
        from star_vlm.qa.records import QA_FILES

        build_bench(task.dataroot, task.version, out / "bench", cfg, overwrite=True, progress=False)
        metrics = evaluate(task.model, [out / "bench" / f for f in QA_FILES.values()], out / "eval",
                           split=task.model_split)
        row["model_metrics"] = metrics["label"]["all"]
    return row


def _check_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise StarVLMError(f"{out}: --out exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not (out / STRESS_FILE).is_file():
        raise StarVLMError(f"{out}: not empty and not an earlier stress run (no {STRESS_FILE}); choose another --out")


def run_stress(cfg: StressConfig, parameter: SweepParameter, out: str | Path, progress: bool = True) -> dict:
    """Run the sweep; write OUT/stress.json, OUT/stress.md and the curve plot; return the result."""
    from star_vlm.stress.plots import plot_sweep
    from star_vlm.stress.table import markdown_table

    out = Path(out)
    _check_out(out)
    out.mkdir(parents=True, exist_ok=True)
    sim_overrides = (f"scenes={cfg.scenes}", f"scene_seconds={cfg.scene_seconds}", f"seed={cfg.seed}")
    if parameter.side == "pipeline":
        base = out / "data" / "base"
        version = generate_scenes(cfg.sim_config, list(sim_overrides), base)
        roots = [base] * len(cfg.values)
    else:
        from simradar.config import load_sim_config

        version = load_sim_config(cfg.sim_config, list(sim_overrides)).export.version
        roots = [out / "data" / f"point_{i:02d}" for i in range(len(cfg.values))]
    tasks = [PointTask(i, float(v), parameter, cfg.sim_config, sim_overrides, str(roots[i]), version,
                       cfg.bench_config, str(out / "points" / f"{i:02d}"), cfg.model, cfg.model_split)
             for i, v in enumerate(cfg.values)]
    rows = []
    with ProcessPoolExecutor(max_workers=min(cfg.workers, len(tasks))) as pool:
        futures = [pool.submit(run_point, t) for t in tasks]
        for future in tqdm(as_completed(futures), total=len(futures), desc=f"stress {parameter.name}",
                           disable=not progress, file=sys.stderr, dynamic_ncols=True):
            rows.append(future.result())
    rows.sort(key=lambda r: r["index"])
    result = finite_or_none({
        **provenance(out / "data", version, cfg),  # dataroot: the generated scenes (one folder per data-side point)
        "parameter": {"name": parameter.name, "unit": parameter.unit, "side": parameter.side, "key": parameter.key,
                      "description": parameter.description},
        "metric_names": {name: label for name, label in POINT_METRICS},
        "points": rows,
    })
    result["plot"] = plot_sweep(result, out / f"{parameter.name}.png")
    (out / TABLE_FILE).write_text(markdown_table(result), encoding="utf-8")
    write_json(out / STRESS_FILE, result, indent=1, sort_keys=False)
    return result
