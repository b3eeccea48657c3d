"""Handing freed heap memory back to the operating system.

A browser that joins the studio gets the whole page (scene meshes, every
widget) in large messages that are freed again when it leaves. glibc's malloc
keeps such freed memory inside the process (in the arenas of viser's and the
control loop's threads) rather than returning it, so a studio that sees
browsers come and go for an hour grows its resident set by tens of MiB that
hold nothing. `release_free_heap` asks malloc to return it (`malloc_trim`),
and `limit_arenas` keeps the threads to a few arenas (glibc makes up to
eight per core, and memory freed in one is not reused by another), as
`MALLOC_ARENA_MAX` would; on a C library without those calls both do
nothing. `rss_mb` measures the result.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import resource
from collections.abc import Callable

M_ARENA_MAX = -8  # glibc's mallopt parameter number (malloc.h)
LONG_RUN_ARENAS = 2  # the control loop's and the page's threads, each its own


@functools.cache
def _libc_call(name: str, argtypes: tuple[type, ...]) -> Callable[..., int] | None:
    """The C library's function `name` returning int, or None when the C library has none."""
    path = ctypes.util.find_library("c")
    call = getattr(ctypes.CDLL(path), name, None) if path is not None else None
    if call is not None:
        call.argtypes, call.restype = list(argtypes), ctypes.c_int
    return call


def release_free_heap() -> bool:
    """Return the free memory of every malloc arena to the system; whether any was returned (False also when
    the C library cannot)."""
    trim = _libc_call("malloc_trim", (ctypes.c_size_t,))
    return bool(trim(0)) if trim is not None else False


def limit_arenas(arenas: int = LONG_RUN_ARENAS) -> bool:
    """Let malloc make at most `arenas` arenas from now on (for a process that runs for hours with threads that
    come and go: browsers' connections, link restarts); whether the C library took it."""
    mallopt = _libc_call("mallopt", (ctypes.c_int, ctypes.c_int))
    return bool(mallopt(M_ARENA_MAX, arenas)) if mallopt is not None else False


def rss_mb() -> float:
    """This process's resident set size [MiB] (Linux)."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * resource.getpagesize() / 2**20
