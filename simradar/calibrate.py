"""`simradar calibrate`: fit radar parameters so that simulated statistics approach a target dataset's.

The target is a `compare.json` written by `star-vlm compare` (its real side: real nuScenes or another dataset).
Each candidate parameter vector is simulated (`generate`, same seed for every candidate: common random numbers)
and measured by running the `star-vlm compare` PROGRAM on it against the target's saved real-side samples. So
every statistic and distance has one implementation (in star_vlm, shared with the comparison report) while
simradar never imports star_vlm. Objective: the sum of the unitless gaps (KS statistic / total variation) of the
chosen statistics. Optimiser: a coarse grid over each parameter's bounds (normalised to [0, 1]), then a bounded
refinement (scipy.optimize: Brent for one parameter, Nelder-Mead otherwise) with a fixed evaluation budget.
"""
from __future__ import annotations

import itertools
import json
import math
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import minimize, minimize_scalar

from simradar.config import SimConfig, load_sim_config
from simradar.errors import SimulationInputError
from simradar.generate import generate
from typedyaml import ConfigError, dump_yaml

# Fit-able radar parameters (keys of rig.radar) and their search bounds, in their own units.
PARAMETERS: dict[str, tuple[float, float]] = {
    "velocity_noise_mps": (0.0, 1.0),
    "azimuth_noise_deg": (0.0, 2.0),
    "reference_snr_db": (-10.0, 20.0),
    "clutter_rate_per_sweep": (0.0, 20.0),
    "clutter_rcs_mean_dbsm": (-10.0, 10.0),
    "ghost_probability": (0.0, 1.0),
    "underbody_probability": (0.0, 1.0),
    # quality-field models (simradar/radar/fields.py)
    "child_margin_db": (0.0, 20.0),
    "low_rcs_threshold_dbsm": (-10.0, 5.0),
    "ambiguity_snr_db": (-10.0, 20.0),
    "stationary_candidate_probability": (0.0, 1.0),
    "weak_candidate_probability": (0.0, 1.0),
    "position_rms_floor_m": (0.1, 2.0),
    "range_rms_snr_scale": (0.0, 10.0),
    "azimuth_rms_floor_deg": (0.1, 3.0),
    "azimuth_rms_snr_scale": (0.0, 5.0),
    "velocity_rms_snr_scale_mps": (0.0, 2.0),
}
# The radar-file statistics (what a folder of loose real pcds and a size list give): `--statistics raw`.
RAW_FILE_STATISTICS = (
    "radar.keyframe_raw_count", "radar.keyframe_at_cap", "radar.raw.range_m", "radar.raw.rcs_dbsm",
    "radar.raw.default_filter", "radar.raw.invalid_state", "radar.raw.ambig_state", "radar.raw.dyn_prop",
    "radar.raw.pdh0", "radar.raw.x_rms", "radar.raw.y_rms", "radar.raw.vx_rms", "radar.raw.vy_rms",
)
# Default statistics: those read from the radar files alone (what the radar parameters act on).
DEFAULT_STATISTICS = (
    "radar.points_raw_per_keyframe_count", "radar.points_filtered_per_keyframe_count", "radar.range_m",
    "radar.azimuth_deg", "radar.rcs_dbsm", "radar.radial_velocity_mps", "radar.radial_velocity_comp_mps",
    "radar.dyn_prop",
)
COMPARE_PROGRAM = (sys.executable, "-m", "star_vlm.cli", "compare")


class CalibrationError(SimulationInputError):
    """The target, a parameter name or the compare program is unusable; the message says which."""


@dataclass(frozen=True)
class Target:
    """What a candidate is compared against: the target's real-side samples and bench config."""

    compare_json: Path
    samples_file: Path
    bench_config: dict
    statistics: tuple[str, ...]


def read_target(path: str | Path, statistics: tuple[str, ...] = DEFAULT_STATISTICS) -> Target:
    """The target compare.json; CalibrationError naming the file and field if it cannot serve as a target."""
    path = Path(path)
    if not path.is_file():
        raise CalibrationError(f"{path}: target compare.json not found")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise CalibrationError(f"{path}: not valid JSON ({exc})") from None
    for key in ("samples_files", "config", "statistics"):
        if key not in data:
            raise CalibrationError(f"{path}: field '{key}' missing (not a star-vlm compare.json?)")
    unknown = [s for s in statistics if s not in data["statistics"]]
    if unknown:
        raise CalibrationError(f"{path}: statistics {unknown} not in the target; valid: {', '.join(data['statistics'])}")
    samples = Path(data["samples_files"]["real"])
    samples = samples if samples.is_absolute() else path.parent / samples
    if not samples.is_file():
        raise CalibrationError(f"{path}: real-side samples file {samples} not found")
    return Target(path, samples, data["config"], tuple(statistics))


def expand_statistics(statistics: tuple[str, ...]) -> tuple[str, ...]:
    """The statistic names, with the name 'raw' standing for RAW_FILE_STATISTICS (a loose-pcd target)."""
    out: list[str] = []
    for name in statistics:
        out += RAW_FILE_STATISTICS if name == "raw" else [name]
    return tuple(dict.fromkeys(out))


def export_overrides(target: Target) -> list[str]:
    """Write only the camera frames the pipeline reads: keyframes and the temporal frames before them."""
    frames = target.bench_config.get("frames", {})
    before = (int(frames.get("count", 3)) - 1) * int(frames.get("stride", 2))
    return ["export.camera_frames=keyframes_and_previous", f"export.frames_before_keyframe={before}"]


def parameter_bounds(names: list[str], bounds: dict[str, tuple[float, float]] | None = None
                     ) -> dict[str, tuple[float, float]]:
    """Search bounds of each named parameter (PARAMETERS, or `bounds` where given); ConfigError on a bad name."""
    unknown = [n for n in [*names, *(bounds or {})] if n not in PARAMETERS]
    if unknown or not names:
        raise ConfigError(f"calibrate --params: unknown or no parameter {unknown}; valid: {', '.join(PARAMETERS)}")
    out = {n: tuple((bounds or {}).get(n, PARAMETERS[n])) for n in names}
    for n, (lo, hi) in out.items():
        if not lo < hi:
            raise ConfigError(f"calibrate --bounds: {n} needs low < high, got {lo}:{hi}")
    return out


@dataclass(frozen=True)
class Evaluation:
    values: dict[str, float]  # parameter -> value, own units
    objective: float  # summed gaps (unitless)
    gaps: dict[str, float]  # statistic -> gap


class Calibrator:
    """Evaluates candidate parameter vectors (cached), each one a generated dataset measured by `star-vlm compare`."""

    def __init__(self, base: SimConfig, bounds: dict[str, tuple[float, float]], target: Target, work: Path,
                 compare_program: tuple[str, ...] = COMPARE_PROGRAM):
        self.base, self.bounds, self.target, self.work = base, dict(bounds), target, Path(work)
        self.names = list(self.bounds)
        self.compare_program = compare_program
        self.history: list[Evaluation] = []
        self._cache: dict[tuple[float, ...], Evaluation] = {}
        self.work.mkdir(parents=True, exist_ok=True)
        self.bench_yaml = self.work / "bench_config.yaml"
        self.bench_yaml.write_text(yaml.safe_dump(target.bench_config, sort_keys=False), encoding="utf-8")

    def values(self, unit: np.ndarray) -> dict[str, float]:
        """Parameter values of a point of the normalised box [0, 1]^d (clipped into it)."""
        u = np.clip(np.asarray(unit, dtype=float), 0.0, 1.0)
        return {n: float(lo + ui * (hi - lo)) for (n, (lo, hi)), ui in zip(self.bounds.items(), u)}

    def unit(self, values: dict[str, float]) -> np.ndarray:
        return np.array([(values[n] - lo) / (hi - lo) for n, (lo, hi) in self.bounds.items()])

    def config(self, values: dict[str, float]) -> SimConfig:
        data = self.base.model_dump(mode="json")
        data["rig"]["radar"].update(values)
        return SimConfig.model_validate(data)

    def __call__(self, unit: np.ndarray) -> float:
        values = self.values(unit)
        key = tuple(round(v, 9) for v in values.values())
        if key not in self._cache:
            self._cache[key] = self._evaluate(values, len(self._cache))
            self.history.append(self._cache[key])
        return self._cache[key].objective

    def _evaluate(self, values: dict[str, float], index: int) -> Evaluation:
        root, out = self.work / "candidate", self.work / f"compare_{index:03d}"
        generate(self.config(values), root, overwrite=root.exists(), show_progress=False)
        cmd = [*self.compare_program, "--sim", str(root), "--sim-version", self.base.export.version,
               "--real-samples", str(self.target.samples_file), "--out", str(out), "--config", str(self.bench_yaml),
               "--no-plots", "--no-progress"]
        try:
            run = subprocess.run(cmd, capture_output=True, text=True, check=False)
        except OSError as exc:
            raise CalibrationError(f"cannot run the compare program {cmd[0]}: {exc}") from None
        if run.returncode != 0:
            raise CalibrationError(f"'{' '.join(cmd[:4])}' failed (exit {run.returncode}): {run.stderr.strip()[-400:]}")
        stats = json.loads((out / "compare.json").read_text(encoding="utf-8"))["statistics"]
        gaps = {s: stats[s]["gap"] for s in self.target.statistics}
        finite = [g for g in gaps.values() if g is not None and math.isfinite(g)]
        objective = float(sum(finite)) + (len(gaps) - len(finite))  # a statistic without data counts as gap 1
        return Evaluation(values, objective, gaps)


def optimise(calibrator: Calibrator, budget: int, grid_points: int) -> Evaluation:
    """Coarse grid then bounded refinement; at most `budget` distinct evaluations."""
    d = len(calibrator.names)
    levels = np.linspace(0.0, 1.0, grid_points)
    grid = list(itertools.product(levels, repeat=d))
    if len(grid) > budget:
        raise ConfigError(f"calibrate: a grid of {grid_points} levels over {d} parameters needs {len(grid)} "
                          f"evaluations, more than --budget {budget}")
    for point in grid:
        calibrator(np.array(point))
    best = min(calibrator.history, key=lambda e: e.objective)
    left = budget - len(calibrator.history)
    start = calibrator.unit(best.values)
    if left > 0 and d == 1:
        step = 1.0 / max(grid_points - 1, 1)
        lo, hi = max(0.0, start[0] - step), min(1.0, start[0] + step)
        minimize_scalar(lambda u: calibrator(np.array([u])), bounds=(lo, hi), method="bounded",
                        options={"maxiter": left, "xatol": 1e-3})
    elif left > 0:
        minimize(calibrator, start, method="Nelder-Mead",
                 options={"maxfev": left, "initial_simplex": _simplex(start, 0.5 / max(grid_points - 1, 1)),
                          "xatol": 1e-3, "fatol": 1e-4})
    return min(calibrator.history, key=lambda e: e.objective)


def _simplex(start: np.ndarray, step: float) -> np.ndarray:
    d = len(start)
    out = np.repeat(start[None, :], d + 1, axis=0)
    for i in range(d):
        out[i + 1, i] += step if start[i] + step <= 1.0 else -step
    return out


def calibrate(config_path: str | Path, target_path: str | Path, names: list[str], out: str | Path, work: str | Path,
              budget: int = 12, grid_points: int = 4, overrides: list[str] | None = None,
              statistics: tuple[str, ...] = DEFAULT_STATISTICS, bounds: dict[str, tuple[float, float]] | None = None,
              compare_program: tuple[str, ...] = COMPARE_PROGRAM) -> Evaluation:
    """Fit `names` to the target; write the fitted rig YAML to `out` and the history to WORK/calibration.json."""
    box = parameter_bounds(names, bounds)
    statistics = expand_statistics(statistics)
    if budget < 1 or grid_points < 2:
        raise ConfigError(f"calibrate: budget must be >= 1 and grid points >= 2, got {budget}, {grid_points}")
    target = read_target(target_path, statistics)
    base = load_sim_config(config_path, list(overrides or []) + export_overrides(target))
    calibrator = Calibrator(base, box, target, Path(work), compare_program)
    best = optimise(calibrator, budget, grid_points)
    rig = calibrator.config(best.values).rig
    header = (f"# simradar calibrate: radar parameters fitted to {target.compare_json}\n"
              f"# fitted: {', '.join(f'{k} = {v:.4g}' for k, v in best.values.items())}; objective (summed gaps) "
              f"{best.objective:.4f} after {len(calibrator.history)} evaluations (seed {base.seed})\n")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(header + dump_yaml(rig), encoding="utf-8")
    history = [{"values": e.values, "objective": e.objective, "gaps": e.gaps} for e in calibrator.history]
    (Path(work) / "calibration.json").write_text(json.dumps(
        {"target": str(target.compare_json), "parameters": names, "bounds": box,
         "statistics": list(target.statistics), "seed": base.seed, "budget": budget, "grid_points": grid_points,
         "best": {"values": best.values, "objective": best.objective, "gaps": best.gaps}, "history": history},
        indent=1), encoding="utf-8")
    return best
