"""The server's processes cap glibc's malloc arenas (genmos.server.malloc): threads that
allocate at once share the capped arenas (counted by glibc's malloc_info), the user's
MALLOC_ARENA_MAX wins, a bad cap is refused."""

from __future__ import annotations

import ctypes.util
import os
import subprocess
import sys
import textwrap

import pytest

from genmos.server.malloc import limit_arenas

GLIBC = sys.platform.startswith("linux") and bool(ctypes.util.find_library("c"))

# threads allocating at the same moment; then the arenas glibc made, from malloc_info
_COUNT_ARENAS = textwrap.dedent(
    """
    import ctypes, ctypes.util, re, sys, tempfile, threading
    from genmos.server.malloc import limit_arenas
    print(limit_arenas(int(sys.argv[1])) if sys.argv[1] != "none" else "unset")
    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    libc.malloc.restype = ctypes.c_void_p
    libc.free.argtypes = (ctypes.c_void_p,)
    barrier = threading.Barrier(8)
    def work():
        barrier.wait()
        ptrs = [libc.malloc(1000) for _ in range(20000)]
        barrier.wait()
        for p in ptrs:
            libc.free(p)
    threads = [threading.Thread(target=work) for _ in range(8)]
    for t in threads: t.start()
    for t in threads: t.join()
    libc.fopen.restype = ctypes.c_void_p
    libc.fopen.argtypes = (ctypes.c_char_p, ctypes.c_char_p)
    libc.malloc_info.argtypes = (ctypes.c_int, ctypes.c_void_p)
    libc.fclose.argtypes = (ctypes.c_void_p,)
    with tempfile.NamedTemporaryFile() as f:
        fp = libc.fopen(f.name.encode(), b"w")
        libc.malloc_info(0, fp)
        libc.fclose(fp)
        print(len(re.findall(r"<heap nr=", open(f.name).read())))
    """
)


def _arenas(cap: str) -> tuple[str, int]:
    env = {k: v for k, v in os.environ.items() if k != "MALLOC_ARENA_MAX"}
    out = subprocess.run(
        [sys.executable, "-c", _COUNT_ARENAS, cap], capture_output=True, text=True, env=env,
        timeout=120, check=True,
    ).stdout.split()  # fmt: skip
    return out[0], int(out[1])


@pytest.mark.skipif(not GLIBC, reason="glibc's arenas")
def test_threads_share_the_capped_arenas():
    set_, capped = _arenas("2")
    assert set_ == "True" and capped <= 2
    _, free = _arenas("none")
    assert free > capped  # without the cap the same threads made more (the test can fail)


def test_the_users_malloc_arena_max_wins(monkeypatch):
    monkeypatch.setenv("MALLOC_ARENA_MAX", "4")
    assert limit_arenas() is False


def test_a_cap_below_one_is_refused():
    with pytest.raises(ValueError, match="arenas: expected >= 1"):
        limit_arenas(0)
