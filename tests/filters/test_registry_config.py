"""The filter registry's names and errors, and the bench config's `filter` section."""
import pytest

from star_vlm.config import DEFAULT_CONFIG, FILTER_NAMES, BenchConfig, load_bench_config
from star_vlm.errors import StarVLMError
from star_vlm.filters import FILTERS, get_filter
from star_vlm.filters.registry import ALIASES
from typedyaml import ConfigError


def test_unknown_filter_name_lists_every_valid_one():
    with pytest.raises(StarVLMError) as err:
        get_filter("nearest_lidar")
    message = str(err.value)
    assert "'nearest_lidar' unknown" in message
    for name in FILTER_NAMES:
        assert name in message


def test_config_names_are_the_registry_names_and_aliases():
    assert set(FILTER_NAMES) == set(FILTERS) | set(ALIASES)
    assert get_filter("off") is get_filter("none")


def test_defaults_are_the_paper():
    cfg = load_bench_config(DEFAULT_CONFIG)
    assert cfg.filter.name == "paper"
    assert (cfg.filter.paper.radius_px, cfg.filter.paper.depth_margin_m) == (30.0, 0.3)
    assert cfg == BenchConfig()


def test_config_selects_by_name_and_keeps_each_filters_params(tmp_path):
    cfg = load_bench_config(DEFAULT_CONFIG, ["filter.name=boxes", "filter.boxes.depth_margin_m=0.5"])
    assert cfg.filter.name == "boxes" and cfg.filter.boxes.depth_margin_m == 0.5
    assert cfg.filter.paper.radius_px == 30.0  # other filters' params untouched


@pytest.mark.parametrize("override, needle", [
    ("filter.name=bogus", "filter.name"),
    ("filter.paper.radius_px=0", "filter.paper.radius_px"),
    ("filter.lidar_neighbours.agree_fraction=1.5", "filter.lidar_neighbours.agree_fraction"),
    ("filter.combined.use_lidar=maybe", "filter.combined.use_lidar"),
])
def test_bad_filter_values_name_the_key(override, needle):
    with pytest.raises(ConfigError, match=needle.replace(".", r"\.")):
        load_bench_config(DEFAULT_CONFIG, [override])


def test_unknown_filter_key_names_file_and_valid_keys(tmp_path):
    path = tmp_path / "bench.yaml"
    path.write_text("filter:\n  name: boxes\n  boxes:\n    margin_m: 1\n")
    with pytest.raises(ConfigError, match=r"bench\.yaml: unknown key 'filter\.boxes\.margin_m'; valid keys here: "
                                          r"depth_margin_m, on_box_margin_m"):
        load_bench_config(path)


def test_the_old_occlusion_section_is_refused(tmp_path):
    path = tmp_path / "old.yaml"
    path.write_text("occlusion:\n  mode: nearest\n")
    with pytest.raises(ConfigError, match="unknown key 'occlusion'"):
        load_bench_config(path)
