"""Freed heap memory goes back to the system, and threads share a few malloc arenas (`a1studio.heap`).

Each check runs in a fresh interpreter: the state of malloc in a process that has run other tests (memory
freed and held already, arenas made) would decide the outcome.
"""

from __future__ import annotations

import subprocess
import sys

HELD_MEMORY_SCRIPT = """
from a1studio.heap import release_free_heap, rss_mb
before_mb = rss_mb()
blocks = [bytearray(100_000) for _ in range(400)]  # below malloc's mmap threshold: served from an arena
last = blocks[-1]  # the arena's top stays in use, so free() alone cannot shrink the heap
del blocks
held_mb = rss_mb() - before_mb
released = release_free_heap()
print(held_mb, rss_mb() - before_mb, released, len(last))
"""

ARENA_COUNT_SCRIPT = """
import ctypes, sys, tempfile, threading
from a1studio.heap import limit_arenas
if sys.argv[1] == "limited":
    assert limit_arenas(2)
start, held = threading.Barrier(8), []
def allocate():
    start.wait()
    held.extend(bytearray(100_000) for _ in range(20))
threads = [threading.Thread(target=allocate) for _ in range(8)]
for t in threads: t.start()
for t in threads: t.join()
libc = ctypes.CDLL(None)
libc.fopen.restype = ctypes.c_void_p
libc.fclose.argtypes = [ctypes.c_void_p]
libc.malloc_info.argtypes = [ctypes.c_int, ctypes.c_void_p]
with tempfile.NamedTemporaryFile(suffix=".xml") as report:
    stream = libc.fopen(report.name.encode(), b"w")
    libc.malloc_info(0, stream)
    libc.fclose(stream)
    print(open(report.name).read().count("<heap nr="))
"""


def _python(script: str, *args: str) -> list[str]:
    done = subprocess.run([sys.executable, "-c", script, *args], capture_output=True, text=True, check=True)
    return done.stdout.split()


def test_freed_arena_memory_held_behind_a_live_block_is_returned():
    held_mb, after_mb, released, last_bytes = _python(HELD_MEMORY_SCRIPT)
    assert float(held_mb) > 30.0, "malloc returned the 40 MB by itself: nothing to test"
    assert released == "True"
    assert float(after_mb) < 0.1 * float(held_mb)
    assert int(last_bytes) == 100_000


def test_limited_arenas_stay_at_two_while_eight_threads_allocate():
    assert int(_python(ARENA_COUNT_SCRIPT, "unlimited")[0]) > 2  # glibc's default: up to eight per core
    assert int(_python(ARENA_COUNT_SCRIPT, "limited")[0]) <= 2
