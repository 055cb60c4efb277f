"""Helpers of the sharding tests."""
from __future__ import annotations

import hashlib
from pathlib import Path

SCENES, SECONDS, SEED = 2, 1.0, 11  # 2 scenes of 1 s (2 keyframes each) of the default highway


def tree_digest(root: Path) -> dict[str, str]:
    """sha256 of every file under `root` by relative path (the whole dataset, state files included)."""
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(Path(root).rglob("*")) if p.is_file()}
