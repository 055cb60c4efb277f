"""Typed bench config (unknown keys fail loudly) and the train / eval splits."""
import pytest
from nuscenes.utils import splits as devkit_splits

from star_vlm.config import DEFAULT_CONFIG, BenchConfig, load_bench_config
from star_vlm.config import SplitSection
from star_vlm.qa.splits import MINI_SCENES, assign_splits
from typedyaml import ConfigError


def test_default_yaml_equals_code_defaults():
    assert load_bench_config(DEFAULT_CONFIG) == BenchConfig()


def test_unknown_key_names_file_key_and_choices(tmp_path):
    path = tmp_path / "b.yaml"
    path.write_text("filter:\n  paper:\n    radius: 30\n")
    with pytest.raises(ConfigError, match=r"b\.yaml: unknown key 'filter.paper.radius'; valid keys here: depth_margin_m"):
        load_bench_config(path)


def test_overrides_and_bad_values():
    cfg = load_bench_config(DEFAULT_CONFIG, ["filter.paper.radius_px=40", "radar.filter=all"])
    assert cfg.filter.paper.radius_px == 40 and cfg.radar.filter == "all"
    with pytest.raises(ConfigError, match="radar.filter"):
        load_bench_config(DEFAULT_CONFIG, ["radar.filter=some"])
    with pytest.raises(ConfigError, match="head_px"):
        load_bench_config(DEFAULT_CONFIG, ["marker.head_px=50"])


def test_mini_scene_names_are_the_devkit_mini_split():
    assert MINI_SCENES == set(devkit_splits.mini_train) | set(devkit_splits.mini_val)


def test_nuscenes_rule():
    names = ["scene-0061", "scene-0001", "scene-0916", "scene-0002"]
    out = assign_splits(names, "v1.0-trainval")
    assert out == {"scene-0061": "eval", "scene-0916": "eval", "scene-0001": "train", "scene-0002": "train"}
    assert set(assign_splits(["scene-0061", "scene-0103"], "v1.0-mini").values()) == {"eval"}


def test_by_scene_is_seeded_and_keeps_both_splits():
    names = [f"sim-{i:03d}" for i in range(10)]
    a = assign_splits(names, "v1.0-sim", SplitSection(seed=3, eval_fraction=0.2))
    assert a == assign_splits(list(reversed(names)), "v1.0-sim", SplitSection(seed=3, eval_fraction=0.2))
    assert sum(v == "eval" for v in a.values()) == 2
    seeds = {tuple(sorted(k for k, v in assign_splits(names, "v1.0-sim", SplitSection(seed=s)).items() if v == "eval"))
             for s in range(5)}
    assert len(seeds) > 1
    two = assign_splits(["a", "b"], "v1.0-sim", SplitSection(eval_fraction=0.9))
    assert sorted(two.values()) == ["eval", "train"]
