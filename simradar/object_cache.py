"""Per-object caches for what a scene's unchanging objects give (the traffic hands the same scenery `Boxes` and the
same road geometry to every snapshot of a scene): computed once while the object is alive, keyed by identity."""
from __future__ import annotations

import functools
import weakref
from typing import Callable, TypeVar

T = TypeVar("T")


def once_per_object(compute: Callable[[object], T]) -> Callable[[object], T]:
    """`compute(obj)` cached per live object: the entry is dropped when `obj` is garbage-collected, so a new object
    at a reused id() is computed afresh. The value is shared: `compute` should return read-only arrays."""
    cache: dict[int, tuple[weakref.ref, T]] = {}

    @functools.wraps(compute)
    def cached(obj):
        key = id(obj)
        hit = cache.get(key)
        if hit is not None and hit[0]() is obj:
            return hit[1]
        value = compute(obj)
        cache[key] = (weakref.ref(obj, lambda _ref, key=key: cache.pop(key, None)), value)
        return value

    return cached
