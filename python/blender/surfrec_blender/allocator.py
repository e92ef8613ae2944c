"""glibc's malloc in Blender's process, set as the surfrec command line tool sets its own: a 2 MB
heap pad and a fixed 4 MB mmap threshold, so that the arrays of one frame's reconstruction reuse
the heap memory the previous frame freed instead of being mapped afresh (page by page) every time.
Measured on damsmall frame 12 in Blender 3.4: a re-mesh 0.095 → 0.085 s, with attribute transfer
0.137 → 0.118 s (docs/benchmarks.md). Linux with glibc only; elsewhere, and with
SURFREC_MALLOC=default in the environment (as for the CLI), nothing changes."""
import ctypes
import ctypes.util
import os
import sys

_M_TOP_PAD = -2  # mallopt parameters (malloc.h)
_M_MMAP_THRESHOLD = -3
TUNED = {_M_TOP_PAD: 2 << 20, _M_MMAP_THRESHOLD: 4 << 20}
GLIBC_INITIAL = {_M_TOP_PAD: 128 << 10, _M_MMAP_THRESHOLD: 128 << 10}


def _mallopt():
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        function = libc.mallopt
    except (OSError, AttributeError):
        return None
    function.argtypes = [ctypes.c_int, ctypes.c_int]
    function.restype = ctypes.c_int
    return function


def apply(tuned):
    """Sets the tuned values (tuned=True) or glibc's initial ones (its adaptive mmap threshold
    stays off until Blender restarts). Returns True if malloc took them."""
    if tuned and os.environ.get("SURFREC_MALLOC") == "default":
        return False
    mallopt = _mallopt()
    if mallopt is None:
        return False
    values = TUNED if tuned else GLIBC_INITIAL
    return all(mallopt(parameter, value) == 1 for parameter, value in values.items())
