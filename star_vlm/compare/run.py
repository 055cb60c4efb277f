"""`run_compare`: sample both datasets with the pipeline's code, measure every distance, write the report.

Output: OUT/compare.json (every number named, with units), OUT/report.md (ranking table, one overlaid-histogram
figure per statistic, a frame from each side with its radar points), OUT/samples_sim.npz and OUT/samples_real.npz
(the raw samples, so that `simradar calibrate` and later comparisons can reuse a side without re-reading it).
"""
from __future__ import annotations

import math
from pathlib import Path

from star_vlm.compare.catalogue import STATISTICS
from star_vlm.compare.distances import compare_statistic, w1_key
from star_vlm.compare.references import REFERENCES
from star_vlm.compare.report import write_report
from star_vlm.compare.samples import DatasetSamples, collect_loose_samples, collect_samples, load_samples
from star_vlm.config import BenchConfig
from star_vlm.errors import StarVLMError
from star_vlm.provenance import provenance
from star_vlm.jsonio import finite_or_none, write_json

COMPARE_FILE = "compare.json"
SAMPLES_FILES = {"sim": "samples_sim.npz", "real": "samples_real.npz"}


def _side(flag: str, root: str | Path, version: str, cfg: BenchConfig, progress: bool,
          size_list: str | Path | None = None) -> DatasetSamples:
    """One side's samples: a nuScenes dataroot (ROOT/VERSION exists), else (real side only) a folder of loose pcds."""
    try:
        if flag == "--real" and _loose_folder(Path(root), version):
            return collect_loose_samples(root, size_list, cfg.radar.channel)
        if size_list is not None:
            raise StarVLMError(f"--real-sizes is for a folder of loose pcds; {root} is a nuScenes dataroot")
        return collect_samples(root, version, cfg, progress, label=flag.lstrip("-"))
    except StarVLMError as exc:
        raise StarVLMError(f"{flag} {root}: {exc}") from None


def _loose_folder(root: Path, version: str) -> bool:
    """ROOT is a folder of loose radar pcds: no VERSION folder, no folder holding a sample_data table, some .pcd file.
    A folder with neither raises, naming both forms."""
    if not root.is_dir():
        raise StarVLMError(f"{root}: folder not found")
    if (root / version).is_dir() or any((p / "sample_data.json").is_file() for p in root.iterdir() if p.is_dir()):
        return False
    if next(root.rglob("*.pcd"), None) is None:
        raise StarVLMError(f"{root}: neither a nuScenes dataroot (version folder '{version}' not found) nor a folder "
                           f"of loose radar .pcd files")
    return True


def ranking(statistics: dict[str, dict]) -> list[dict]:
    """Statistics ordered by their unitless gap, largest first (statistics without data last)."""
    rows = []
    for stat in STATISTICS:
        rec = statistics[stat.name]
        row = {"statistic": stat.name, "gap": rec["gap"], "gap_measure": rec["gap_measure"]}
        if stat.kind == "numeric":
            row[w1_key(stat)] = rec[w1_key(stat)]
        rows.append(row)
    rows.sort(key=lambda r: -r["gap"] if r["gap"] is not None and math.isfinite(r["gap"]) else math.inf)
    return [{"rank": i + 1, **r} for i, r in enumerate(rows)]


def run_compare(sim: str | Path, out: str | Path, real: str | Path | None = None, sim_version: str = "v1.0-sim",
                real_version: str = "v1.0-mini", cfg: BenchConfig = BenchConfig(),
                real_samples: str | Path | None = None, plots: bool = True, progress: bool = True,
                real_sizes: str | Path | None = None) -> dict:
    """Compare SIM/SIM_VERSION against REAL/REAL_VERSION, a folder of loose real pcds (with an optional size list
    REAL_SIZES for the keyframe counts), or a saved real-side samples file."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise StarVLMError(f"{out}: --out exists and is not a directory")
    if (real is None) == (real_samples is None):
        raise StarVLMError("give exactly one real side: a dataroot (--real) or a samples file (--real-samples)")
    if real is not None and Path(sim).resolve() == Path(real).resolve() and sim_version == real_version:
        raise StarVLMError(f"--sim and --real are the same dataset ({sim}, version {sim_version})")
    sim_side = _side("--sim", sim, sim_version, cfg, progress)
    if real is not None:
        real_side = _side("--real", real, real_version, cfg, progress, real_sizes)
        real_info = {"dataroot": str(real), "version": real_side.version, "keyframes_used": real_side.keyframes_used,
                     "samples_skipped_count": len(real_side.skipped)}
        if real_side.version == "loose-pcd":
            real_info.update(pcd_files=real_side.keyframes_used, size_list=None if real_sizes is None
                             else str(real_sizes))
        real_values, real_frame = real_side.samples, real_side.frame
    else:
        real_values, real_frame = load_samples(real_samples), None
        real_info = {"samples_file": str(real_samples)}
    out.mkdir(parents=True, exist_ok=True)
    sim_side.save(out / SAMPLES_FILES["sim"])
    if real is not None:
        real_side.save(out / SAMPLES_FILES["real"])
    statistics = {s.name: compare_statistic(s, sim_side.samples[s.name], real_values[s.name]) for s in STATISTICS}
    for name, refs in REFERENCES.items():
        statistics[name]["nuscenes_reference"] = refs
    result = {
        **provenance(None, None, cfg),  # the two datasets are named under "sim" and "real"
        "sim": {"dataroot": str(sim), "version": sim_version, "keyframes_used": sim_side.keyframes_used,
                "samples_skipped_count": len(sim_side.skipped)},
        "real": real_info,
        "statistics": statistics,
        "ranking": ranking(statistics),
        "samples_files": {"sim": SAMPLES_FILES["sim"], "real": SAMPLES_FILES["real"] if real is not None
                          else str(real_samples)},
        "notes": {
            "gap": "unitless in [0, 1]: KS statistic (numeric) or total variation distance (categorical); the "
                   "ranking sorts by it, largest first",
            "w1": "Wasserstein-1 distance in the statistic's unit (field w1_<unit>)",
            "nuscenes_reference": "published real-nuScenes figures (see 'match' for how close the definition is)",
        },
    }
    result = finite_or_none(result)
    if plots:
        result["report"] = write_report(result, sim_side, real_values, real_frame, out)
    write_json(out / COMPARE_FILE, result, indent=1, sort_keys=False)
    return result
