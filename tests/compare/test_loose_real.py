"""`star-vlm compare --real FOLDER`: loose real radar pcds and a file-size list instead of a nuScenes dataroot."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from star_vlm.cli import main
from star_vlm.compare.radar_files import count_from_size, read_size_list
from star_vlm.errors import StarVLMError

REAL = Path(__file__).resolve().parents[3] / "shared" / "reference" / "real-nuscenes"
SIZES = REAL / "v1.0-mini-keyframe-file-sizes.txt"
needs_real = pytest.mark.skipif(not (REAL / "radar").is_dir(), reason=f"real nuScenes files not at {REAL}")


def test_count_from_size_rule():
    assert count_from_size(4096) == 0 and count_from_size(4096 + 43 * 125) == 125 and count_from_size(9471) == 125
    assert count_from_size(4096 + 42) is None and count_from_size(100) is None


@needs_real
def test_size_list_gives_the_404_front_keyframe_counts():
    counts = read_size_list(SIZES, "RADAR_FRONT")
    # independent count: every RADAR_FRONT keyframe line, (size - 4096) / 43 by plain arithmetic
    lines = [line.split() for line in SIZES.read_text().splitlines() if "samples/RADAR_FRONT/" in line]
    expected = np.array([(int(size) - 4096) / 43 for _, size in lines])
    assert len(counts) == 404
    np.testing.assert_array_equal(np.sort(counts), np.sort(expected))
    assert np.mean(counts == 125) == pytest.approx(0.755, abs=0.001)
    assert np.mean(counts) == pytest.approx(120.4, abs=0.05)


@pytest.fixture
def loose(tmp_path) -> Path:
    folder = tmp_path / "loose"
    shutil.copytree(REAL / "radar", folder / "radar")
    return folder


@needs_real
def test_compare_against_loose_files(noise_pair, loose, tmp_path):
    sim, _ = noise_pair
    out = tmp_path / "out"
    assert main(["compare", "--sim", str(sim), "--real", str(loose), "--real-sizes", str(SIZES), "--out", str(out),
                 "--no-plots", "--no-progress"]) == 0
    result = json.loads((out / "compare.json").read_text())
    stats = result["statistics"]
    assert result["real"]["version"] == "loose-pcd" and result["real"]["pcd_files"] == 3
    assert stats["radar.keyframe_raw_count"]["real"]["count"] == 404
    assert stats["radar.keyframe_at_cap"]["real"]["fractions"]["at_cap"] == pytest.approx(0.755, abs=0.001)
    assert stats["radar.raw.default_filter"]["real"]["fractions"]["kept"] == pytest.approx(0.52, abs=0.001)
    assert stats["radar.raw.range_m"]["real"]["count"] == 375
    assert stats["radar.raw.dyn_prop"]["real"]["fractions"]["1"] == pytest.approx(220 / 375)
    # every radar-file statistic has a gap; statistics that need images and tables have none on the real side
    for name, rec in stats.items():
        if name.startswith(("radar.raw.", "radar.keyframe_")):
            assert rec["gap"] is not None and 0.0 <= rec["gap"] <= 1.0, name
    assert stats["annotations.distance_m"]["gap"] is None
    ranked = [r["statistic"] for r in result["ranking"]]
    assert set(ranked) == set(stats)
    assert all(stats[a]["gap"] >= stats[b]["gap"] for a, b in zip(ranked, ranked[1:])
               if stats[a]["gap"] is not None and stats[b]["gap"] is not None)


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


@needs_real
def test_bad_loose_input_exits_2_naming_file_and_field(noise_pair, loose, tmp_path, capsys):
    sim, _ = noise_pair
    run = lambda real, *extra: main(["compare", "--sim", str(sim), "--real", str(real), *extra,  # noqa: E731
                                     "--out", str(tmp_path / "o"), "--no-plots", "--no-progress"])
    assert run(tmp_path / "missing") == 2
    assert "missing" in _one_error_line(capsys)

    bad_sizes = tmp_path / "sizes.txt"
    bad_sizes.write_text("samples/RADAR_FRONT/a.pcd 9471\nsamples/RADAR_FRONT/b.pcd 9470\n")
    assert run(loose, "--real-sizes", str(bad_sizes)) == 2
    err = _one_error_line(capsys)
    assert "sizes.txt:2" in err and "'size'" in err
    bad_sizes.write_text("samples/RADAR_FRONT/a.pcd nine\n")
    assert run(loose, "--real-sizes", str(bad_sizes)) == 2
    assert "sizes.txt:1" in (err := _one_error_line(capsys)) and "'size'" in err

    victim = sorted((loose / "radar").glob("*.pcd"))[0]
    data = victim.read_bytes()
    victim.write_bytes(data[:1000])  # truncated inside the records
    assert run(loose) == 2
    err = _one_error_line(capsys)
    assert victim.name in err and "truncated" in err and "WIDTH" in err
    victim.write_bytes(data.replace(b"FIELDS x y z", b"FIELDS x q z", 1))  # corrupt header
    assert run(loose) == 2
    err = _one_error_line(capsys)
    assert victim.name in err and "FIELDS" in err


def test_folder_without_pcds_or_tables(tmp_path):
    from star_vlm.compare.run import _loose_folder

    (tmp_path / "a.txt").write_text("x")
    with pytest.raises(StarVLMError, match="neither a nuScenes dataroot"):
        _loose_folder(tmp_path, "v1.0-mini")
