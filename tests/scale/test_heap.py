"""The heap top pad that keeps frame buffers mapped between frames (simradar.heap)."""
import ctypes
import ctypes.util
import platform

import pytest

from simradar.heap import keep_freed_memory


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="glibc only")
def test_glibc_accepts_the_pad():
    assert keep_freed_memory() is True
    assert ctypes.CDLL(ctypes.util.find_library("c")).mallopt(-2, 128 << 10) == 1  # back to glibc's default
