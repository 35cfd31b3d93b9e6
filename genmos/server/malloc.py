"""How the server's processes use the C allocator: few glibc malloc arenas.

glibc gives each thread that allocates while the others hold the arenas a new arena, up to 8
per core. The in-process server runs a robot's calls on any of its many gRPC threads, so each
robot's tables end up spread over a dozen arenas whose free space the other threads cannot
reuse: at 16 ``local16`` robots that cost a third of the memory per robot. The threads take
turns on the GIL anyway, so a few arenas cost no parallelism. ``MALLOC_ARENA_MAX`` in the
environment (the user's choice) wins; other C libraries are left as they are.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os

M_ARENA_MAX = -8  # glibc's mallopt parameter
DEFAULT_ARENAS = 2


def limit_arenas(n: int = DEFAULT_ARENAS) -> bool:
    """Cap this process's malloc arenas at ``n`` (glibc only, before threads allocate);
    True if the cap was set here."""
    if n < 1:
        raise ValueError(f"arenas: expected >= 1, got {n}")
    if "MALLOC_ARENA_MAX" in os.environ:
        return False
    name = ctypes.util.find_library("c")
    if not name:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
        libc.gnu_get_libc_version  # noqa: B018 (glibc only: mallopt numbers differ elsewhere)
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(M_ARENA_MAX, int(n)))
