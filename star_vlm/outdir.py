"""The one --out rule of every star-vlm writer (bench, audit, tad, ...): an existing non-empty directory is written
into only with --overwrite, and an --out that is a file is refused."""
from __future__ import annotations

from pathlib import Path

from star_vlm.errors import StarVLMError


def check_out(out: str | Path, overwrite: bool, what: str = "files") -> Path:
    """`out` as a Path; StarVLMError naming it if it is a file, or a non-empty directory without `overwrite`."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise StarVLMError(f"{out}: --out exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise StarVLMError(f"{out}: output directory is not empty (pass --overwrite to replace its {what})")
    return out
