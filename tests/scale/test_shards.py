"""Sharded generation: the same bytes for any worker count and either backend; scenes independent of their order;
an interrupted or killed scene costs only its own rerun; the merge rebuilds the tables from the fragments."""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from scale_runs import SCENES, SECONDS, SEED, tree_digest

from simradar.export import layout
from simradar.generate import generate
from simradar.parallel import traffic_pass


def test_two_workers_write_the_same_bytes(config, serial_run, tmp_path):
    root = tmp_path / "sim"
    result = generate(config, root, show_progress=False, workers=2)
    assert result.scenes_generated == tuple(range(SCENES))
    assert tree_digest(root) == tree_digest(serial_run)


def test_ray_backend_writes_the_same_bytes(config, serial_run, tmp_path):
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        root = tmp_path / "sim"
        generate(config, root, show_progress=False, ray_address="auto")
    finally:
        ray.shutdown()
    assert tree_digest(root) == tree_digest(serial_run)


def test_scene_bodies_depend_on_the_scene_only(config, serial_run):
    """A fragment lists the bodies its own traffic meets (first seen first), not the ones new to the run: the list
    a worker that simulates scene 2 alone finds is the serial run's, and the dataset's registry is their ordered
    union."""
    registry: list[str] = []
    for scene in range(SCENES):
        fragment = json.loads((serial_run / layout.fragment_path(scene)).read_text())
        ids, _ = traffic_pass(config, scene)
        assert fragment["instances"] == ids
        registry += [i for i in ids if i not in registry]
    assert json.loads((serial_run / layout.instances_path()).read_text()) == registry
    scenery = [i for i in registry if i.startswith("scenery/")]
    assert len(scenery) == len(set(scenery)) and len(scenery) > 0  # shared scenery ids keep one index


def test_interrupted_scene_is_the_only_one_redone(config, serial_run, tmp_path):
    root = tmp_path / "sim"
    shutil.copytree(serial_run, root)
    # Scene 1 was cut mid-way: no fragment, one file half-written as a temp file, tables never assembled.
    (root / layout.fragment_path(1)).unlink()
    jpg = next(root.glob("samples/CAM_FRONT/*-0001__*.jpg"))
    jpg.with_name(f".{jpg.name}.simradar-tmp").write_bytes(b"partial")
    jpg.unlink()
    shutil.rmtree(root / "v1.0-sim")
    result = generate(config, root, resume=True, show_progress=False, workers=2)
    assert result.scenes_generated == (1,)
    assert tree_digest(root) == tree_digest(serial_run)


def test_merge_rebuilds_the_tables_from_the_fragments(serial_run, tmp_path):
    from simradar.cli import main

    root = tmp_path / "sim"
    shutil.copytree(serial_run, root)
    shutil.rmtree(root / "v1.0-sim")
    (root / layout.instances_path()).unlink()
    assert main(["merge", str(root)]) == 0
    assert tree_digest(root) == tree_digest(serial_run)


def test_merge_names_a_missing_fragment(serial_run, tmp_path, capsys):
    from simradar.cli import main

    root = tmp_path / "sim"
    shutil.copytree(serial_run, root)
    (root / layout.fragment_path(1)).unlink()
    assert main(["merge", str(root)]) == 2
    err = capsys.readouterr().err
    assert "[1]" in err and len(err.strip().splitlines()) == 1


def _pool_workers(pid: int) -> list[int]:
    """Processes under `pid` forked by a multiprocessing fork server (the pool's workers)."""
    parent, cmdline = {}, {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            parent[int(stat.parent.name)] = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            cmdline[int(stat.parent.name)] = (stat.parent / "cmdline").read_bytes()
        except (OSError, ValueError):
            continue

    def under(p: int) -> bool:
        while p > 1:
            p = parent.get(p, 0)
            if p == pid:
                return True
        return False

    return [p for p, pp in parent.items() if under(p) and b"forkserver" in cmdline.get(pp, b"")]


@pytest.mark.slow  # a real SIGKILL in a CLI run (the pool's own rerun is tested fast in test_pool.py)
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="finds the workers through /proc")
def test_worker_killed_mid_scene_costs_only_a_rerun(config, serial_run, tmp_path):
    """SIGKILL a pool worker while it writes its scene: the run still ends with the serial run's bytes."""
    root = tmp_path / "sim"
    cmd = [sys.executable, "-m", "simradar.cli", "generate", "--out", str(root), "--no-progress", "--workers", "2",
           "--scenes", str(SCENES), "--seconds", str(SECONDS), "--seed", str(SEED)]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    killed = None
    deadline = time.monotonic() + 120
    while killed is None and proc.poll() is None and time.monotonic() < deadline:
        if any((root / "samples" / "CAM_FRONT").glob("*.jpg")):  # the sensor pass has started
            workers = _pool_workers(proc.pid)
            if workers:
                killed = workers[0]
                os.kill(killed, signal.SIGKILL)
        time.sleep(0.02)
    _, err = proc.communicate(timeout=300)
    assert killed is not None, "no worker was caught mid-scene"
    assert proc.returncode == 0, err
    assert tree_digest(root) == tree_digest(serial_run)
