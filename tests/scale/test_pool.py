"""The local pool: results for every task, a task whose worker dies rerun on a fresh worker (and only that task),
a task's own error raised in the parent."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from simradar.errors import SimulationInputError
from simradar.parallel import MAX_ATTEMPTS, WorkerLostError, _map_local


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


def test_every_result_and_a_rerun_of_the_lost_task_only(tmp_path):
    items = [(str(tmp_path), x, 2) for x in range(5)]
    results = dict(_map_local(square_once_dying, items, 2))
    assert results == {x: x * x for x in range(5)}
    runs = {x: (tmp_path / f"runs-{x}").read_text() for x in range(5)}
    assert runs == {0: ".", 1: ".", 2: "..", 3: ".", 4: "."}


def test_a_task_that_always_kills_its_worker_gives_up(tmp_path):
    with pytest.raises(WorkerLostError, match=f"{MAX_ATTEMPTS} times"):
        list(_map_local(always_dying, [(1,)], 1))


def test_a_task_error_is_raised_in_the_parent():
    with pytest.raises(SimulationInputError, match="task 0: bad input"):
        list(_map_local(bad_input, [(0,)], 1))
