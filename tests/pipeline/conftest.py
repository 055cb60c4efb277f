"""Fixtures of the pipeline tests: the hand-built tiny dataroot, and its bench output built once."""
import shutil
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import tinyroot  # noqa: E402


@pytest.fixture(scope="session")
def tiny_root(tmp_path_factory) -> Path:
    return tinyroot.build(tmp_path_factory.mktemp("tiny") / "root")


@pytest.fixture
def tiny_copy(tiny_root, tmp_path) -> Path:
    """A private copy to break on purpose."""
    return Path(shutil.copytree(tiny_root, tmp_path / "root"))


@pytest.fixture(scope="session")
def tiny_bench(tiny_root, tmp_path_factory) -> Path:
    from star_vlm.qa.build import build_bench

    out = tmp_path_factory.mktemp("tiny_bench") / "out"
    build_bench(tiny_root, tinyroot.VERSION, out, progress=False)
    return out
