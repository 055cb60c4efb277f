"""The main job end to end on a very small setting (both domains): every step runs, the report holds every
method's row and the goal verdicts, a rerun keeps the first run's timings and reuses the finished model."""
import json

import pytest

from star_vlm.main_job import load_run_config, run_main_job
from typedyaml import ConfigError

FRAMES = "[export.camera_frames=keyframes_and_previous, export.frames_before_keyframe=3]"
SMALL = [
    f"sim=[{{name: highway, config: configs/sim/highway.yaml, scenes: 2, scene_seconds: 3.0, overrides: {FRAMES}}}, "
    f"{{name: urban, config: configs/sim/urban.yaml, seed: 1, scenes: 2, scene_seconds: 3.0, overrides: {FRAMES}}}]",
    "bench.overrides=[frames.count=2, frames.stride=3, split.eval_fraction=0.5]",
    "train.overrides=[optim.max_steps=3, optim.batch_size=2, optim.warmup_steps=1, save_every_steps=3]",
    "eval.max_records_per_group=4",
]


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    out = tmp_path_factory.mktemp("job") / "out"
    report = run_main_job(out, load_run_config(overrides=SMALL))
    return out, report


def test_main_job_small(job):
    out, report = job
    text = report.read_text()
    for title in ("Tiny Qwen3-VL", "Prior", "Optical flow", "Oracle", "**highway**", "**urban**", "N/A rate:",
                  "## Conclusion", "## Time and machine load"):
        assert title in text, title
    results = json.loads((out / "results.json").read_text())
    oracle = results["metrics"]["oracle"]["truth"]["radar"]
    assert oracle["motion"]["accuracy"] == 1.0 and oracle["radial_velocity"]["mae_mps"] < 0.006  # two-decimal answers
    assert set(results["by_domain"]) == {"highway", "urban"}
    assert len(results["goals"]) == 4
    for name in ("radial_velocity_scatter.png", "loss.png", "example.png"):
        assert (out / "figures" / name).stat().st_size > 0
    assert (out / "audit" / "urban" / "audit.json").is_file() and (out / "bench" / "highway" / "qa_radar.jsonl").is_file()


def test_rerun_keeps_timings_and_reuses_the_model(job, capsys):
    out, _ = job
    final = out / "model" / "final" / "model.safetensors"
    before = final.stat().st_mtime_ns
    run_main_job(out, load_run_config(overrides=SMALL))
    runs = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert len(runs) == 2 and runs[0]["training"] == "fresh" and runs[1]["training"] == "reuse"
    assert "train" in runs[0]["timings_s"] and "train" not in runs[1]["timings_s"]
    assert final.stat().st_mtime_ns == before
    assert "holds an earlier run" in capsys.readouterr().out
    assert (out / "report.md").read_text().count("- run ") == 2


def test_run_config_needs_one_seed_per_dataset():
    with pytest.raises(ConfigError, match="its own seed"):
        load_run_config(overrides=["sim=[{name: a}, {name: b}]"])


def test_run_config_rejects_unknown_keys():
    with pytest.raises(ConfigError, match="unknown key 'eval.max_record'"):
        load_run_config(overrides=["eval.max_record=3"])


def test_truth_labels_follow_the_truth_files(job):
    """Radar records of points not truly visible are dropped, the others carry the truth npz values (read here
    directly from the files); anno / ego records take the truth mapping's values."""
    import numpy as np

    from star_vlm.evaluate.parse import parse_answer
    from star_vlm.evaluate.records import read_qa
    from star_vlm.experiment.truth_labels import truth_labelled

    out, _ = job
    data = out / "data" / "highway"
    radar = read_qa(out / "bench" / "highway" / "qa_radar.jsonl")
    relabelled = {r.id: r for r in truth_labelled(data, "v1.0-sim", radar)}
    tables = {r["token"]: r["filename"] for r in json.loads((data / "v1.0-sim" / "sample_data.json").read_text())}
    dropped = 0
    for r in radar:
        name = tables[r.radar_token]
        npz = np.load(data / "truth" / name.split("/")[1] / (name.split("/")[-1].rsplit(".", 1)[0] + ".npz"))
        if not npz["visible"][r.point_index]:
            assert r.id not in relabelled
            dropped += 1
            continue
        new = relabelled[r.id]
        if r.task == "motion":
            assert new.label == ("moving" if npz["moving"][r.point_index] else "static")
            assert parse_answer("motion", new.answer) == new.label
        else:
            assert new.label == pytest.approx(float(npz["radial_velocity_mps"][r.point_index]))
            assert parse_answer("radial_velocity", new.answer) == pytest.approx(new.label, abs=0.006)
    assert len(relabelled) + dropped == len(radar)
