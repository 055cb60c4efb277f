"""simradar.object_cache.once_per_object: one computation per live object, none kept for a dead one."""
import gc

from simradar.object_cache import once_per_object


class Thing:
    pass


def test_computed_once_per_live_object_and_dropped_with_it():
    calls = []

    @once_per_object
    def value(obj):
        calls.append(obj)
        return len(calls)

    a, b = Thing(), Thing()
    assert (value(a), value(a), value(b), value(a)) == (1, 1, 2, 1)
    assert calls == [a, b]
    del a
    gc.collect()
    c = Thing()  # may reuse the id of the dead `a`: computed afresh either way
    assert value(c) == 3 and value(b) == 2
