"""The local pool: results for every task, a task whose worker dies rerun on a fresh worker (and only that task),
a task's own error raised in the parent, the same workers for every map."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from simradar.errors import SimulationInputError
from simradar.parallel import MAX_ATTEMPTS, LocalPool, WorkerLostError


def square_once_dying(folder: str, x: int, die_on: int) -> int:
    """x * x; the first run of task `die_on` kills its own process (a worker lost mid-task)."""
    runs = Path(folder) / f"runs-{x}"
    with open(runs, "a") as f:
        f.write(".")
    if x == die_on and runs.read_text() == ".":
        os._exit(9)
    return x * x


def always_dying(x: int) -> int:
    os._exit(9)


def bad_input(x: int) -> int:
    raise SimulationInputError(f"task {x}: bad input")


def pid(x: int) -> int:
    return os.getpid()


def _map(fn, items, workers):
    pool = LocalPool(workers)
    try:
        return dict(pool.map(fn, items))
    finally:
        pool.close()


def test_every_result_and_a_rerun_of_the_lost_task_only(tmp_path):
    items = [(str(tmp_path), x, 2) for x in range(5)]
    results = _map(square_once_dying, items, 2)
    assert results == {x: x * x for x in range(5)}
    runs = {x: (tmp_path / f"runs-{x}").read_text() for x in range(5)}
    assert runs == {0: ".", 1: ".", 2: "..", 3: ".", 4: "."}


def test_a_task_that_always_kills_its_worker_gives_up(tmp_path):
    with pytest.raises(WorkerLostError, match=f"{MAX_ATTEMPTS} times"):
        _map(always_dying, [(1,)], 1)


def test_a_task_error_is_raised_in_the_parent():
    with pytest.raises(SimulationInputError, match="task 0: bad input"):
        _map(bad_input, [(0,)], 1)


def test_workers_live_across_maps():
    """The same processes serve every map of a run (what keeps their caches: camera constants, compiled kernels)."""
    pool = LocalPool(2)
    try:
        first = set(dict(pool.map(pid, [(i,) for i in range(4)])).values())
        second = set(dict(pool.map(pid, [(i,) for i in range(4)])).values())
    finally:
        pool.close()
    assert first == second and len(first) <= 2 and os.getpid() not in first
