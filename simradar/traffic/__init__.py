"""Traffic: highway-env roads and vehicles driven at their own rate, read out as world snapshots.

highway-env's package `__init__` registers its gymnasium environments, which imports gymnasium, pandas, matplotlib
and pygame (about 0.5 s of every process's start-up) for nothing the traffic uses: it needs only `highway_env.road`,
`highway_env.vehicle` and `highway_env.utils`. So the first import of this package puts highway-env's package
object in `sys.modules` without running its `__init__` (its submodules import as usual). A process that imported
highway_env before keeps it as it is; one that needs highway-env's gymnasium environments imports highway_env
before simradar.traffic.
"""
from __future__ import annotations

import importlib.util
import sys


def _highway_env_without_gym() -> None:
    if "highway_env" in sys.modules:
        return
    spec = importlib.util.find_spec("highway_env")
    if spec is None or spec.submodule_search_locations is None:
        return  # not installed: the traffic modules' own imports report it
    sys.modules["highway_env"] = importlib.util.module_from_spec(spec)


_highway_env_without_gym()
