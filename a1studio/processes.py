"""Processes and ports on this machine, for benchmarks and tests.

Free loopback ports, child processes that print one "ready" line on stdout
when they can be used, and a stop that always reaps them.
"""

from __future__ import annotations

import contextlib
import queue
import signal
import socket
import subprocess
import threading
from collections.abc import Callable, Iterator

READY_TIMEOUT_S = 30.0


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def free_endpoint() -> str:
    """A zenoh endpoint on a free loopback port."""
    return f"tcp/127.0.0.1:{free_port()}"


def stop_process(proc: subprocess.Popen, timeout_s: float = 5.0) -> None:
    """SIGTERM, then SIGKILL if it does not exit in time."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=timeout_s)


@contextlib.contextmanager
def ready_child(
    argv: list[str],
    ready_prefix: str,
    timeout_s: float = READY_TIMEOUT_S,
    preexec_fn: Callable[[], None] | None = None,
    stderr=subprocess.DEVNULL,
) -> Iterator[subprocess.Popen]:
    """Start `argv`, wait for a stdout line starting with `ready_prefix`, stop it on exit."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=stderr, text=True, preexec_fn=preexec_fn)
    lines: queue.Queue[str] = queue.Queue()
    stdout = proc.stdout
    assert stdout is not None  # stdout=PIPE

    def forward() -> None:
        for line in stdout:
            lines.put(line)

    threading.Thread(target=forward, daemon=True).start()
    try:
        try:
            line = lines.get(timeout=timeout_s)
        except queue.Empty:
            line = ""
        if not line.startswith(ready_prefix):
            raise RuntimeError(f"{' '.join(argv)} did not start (got {line!r})")
        yield proc
    finally:
        stop_process(proc)
