"""The disk cache of the camera constants gives back exactly what the computation returns, keys entries by what
computes them, and falls back to computing when it cannot read or write."""
import dataclasses

import numpy as np
import pytest

from simradar.camera import background, constants_cache, texture
from simradar.camera.config import CameraConfig

SMALL = CameraConfig(width_px=320, height_px=180, fx_px=253.3, fy_px=253.3, cx_px=163.2, cy_px=98.3)


def _fields(value) -> dict:
    return {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}


def _assert_same(a, b):
    fa, fb = _fields(a), _fields(b)
    assert fa.keys() == fb.keys()
    for name in fa:
        x, y = fa[name], fb[name]
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y, equal_nan=True), name
            assert not x.flags.writeable and not y.flags.writeable, name
        else:
            assert type(x) is type(y) and x == y, name


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv(constants_cache.ENV_VAR, str(tmp_path / "cache"))
    texture._grain_tile.cache_clear()
    yield tmp_path / "cache"
    texture._grain_tile.cache_clear()


def _uncached(monkeypatch):
    monkeypatch.setenv(constants_cache.ENV_VAR, "off")
    texture._grain_tile.cache_clear()
    return background.camera_constants.__wrapped__(SMALL), texture.ground_grain.__wrapped__(SMALL)


def test_read_back_constants_are_the_computed_ones(cache, monkeypatch):
    written = background.camera_constants.__wrapped__(SMALL), texture.ground_grain.__wrapped__(SMALL)
    assert sorted(p.name.split("-")[0] for p in cache.iterdir()) == ["camera_constants", "grain_tile", "ground_grain"]
    texture._grain_tile.cache_clear()
    read = background.camera_constants.__wrapped__(SMALL), texture.ground_grain.__wrapped__(SMALL)
    reference = _uncached(monkeypatch)
    for a, b, c in zip(written, read, reference):
        _assert_same(a, c)
        _assert_same(b, c)
    assert np.array_equal(read[1].tile, texture._tile())


def test_off_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    _uncached(monkeypatch)
    assert constants_cache.cache_dir() is None and not any(tmp_path.iterdir())


def test_key_follows_parameters_and_the_computing_code(tmp_path, monkeypatch):
    base = constants_cache.entry_key("camera_constants", SMALL.model_dump_json(), background.COMPUTED_BY)
    other = SMALL.model_copy(update={"width_px": 322})
    assert constants_cache.entry_key("camera_constants", other.model_dump_json(), background.COMPUTED_BY) != base
    module = tmp_path / "formula.py"
    module.write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    before = constants_cache.entry_key("camera_constants", SMALL.model_dump_json(), ("formula",))
    module.write_text("X = 2\n")
    assert constants_cache.entry_key("camera_constants", SMALL.model_dump_json(), ("formula",)) != before


def test_a_corrupt_entry_is_recomputed(cache, monkeypatch):
    background.camera_constants.__wrapped__(SMALL)
    (entry,) = [p for p in cache.iterdir() if p.name.startswith("camera_constants")]
    (entry / "background_rgb.npy").write_bytes(b"not an array")
    _assert_same(background.camera_constants.__wrapped__(SMALL), _uncached(monkeypatch)[0])


def test_an_unwritable_folder_only_costs_the_computation(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv(constants_cache.ENV_VAR, str(blocker / "cache"))  # cannot be created
    arrays = constants_cache.cached_arrays("x", "p", (), lambda: {"a": np.arange(3)})
    assert arrays["a"].tolist() == [0, 1, 2] and not arrays["a"].flags.writeable


def test_old_entries_are_removed_beyond_the_limit(cache, monkeypatch):
    monkeypatch.setattr(constants_cache, "MAX_ENTRIES", 3)
    for i in range(5):
        constants_cache.cached_arrays("x", str(i), (), lambda: {"a": np.arange(i + 1)})
    names = sorted(p.name for p in cache.iterdir())
    assert len(names) == 3
    assert constants_cache.entry_key("x", "4", ()) in names


def test_a_read_only_cache_is_still_read(cache, monkeypatch):
    first = constants_cache.cached_arrays("x", "p", (), lambda: {"a": np.arange(4)})
    monkeypatch.setattr(constants_cache.os, "utime", lambda *a, **k: (_ for _ in ()).throw(PermissionError("ro")))
    again = constants_cache.cached_arrays("x", "p", (), lambda: pytest.fail("recomputed"))
    assert again["a"].tolist() == first["a"].tolist()
