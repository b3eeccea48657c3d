"""The link half of `a1studio soak --zenoh`: a simulated A1 behind a bridge in a child process, flapped at random.

`BridgeChild` runs `a1studio bridge --sim` on one loopback endpoint (plain
TCP, multicast scouting off, as every link of the studio on this machine)
and can kill it (SIGKILL: no goodbye on the link, the bridge's state is lost)
and start a new one on the same endpoint, or pause it (SIGSTOP, then
SIGCONT: the link goes quiet, the bridge's watchdog trips when it resumes).
The studio's zenoh session reconnects to the endpoint on its own; the
operator then arms again through the page (`soak.Fuzzer.recover_link`).

The bridge's stderr goes to a file; a Python traceback in it is an
exception on the bridge's side of the link (a SIGKILL leaves none).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time
from pathlib import Path

from a1studio.processes import free_endpoint, ready_child

ROBOT_ID = "soak"


class BridgeChild:
    """`a1studio bridge --sim` in a child process on a fixed loopback endpoint; `stderr_path` keeps its errors."""

    def __init__(self, stderr_path: Path, seed: int = 0):
        self.endpoint = free_endpoint()
        self.stderr_path = stderr_path
        self.argv = [
            sys.executable,
            "-m",
            "a1studio.cli",
            "bridge",
            "--sim",
            "--listen",
            self.endpoint,
            "--robot-id",
            ROBOT_ID,
            "--seed",
            str(seed),
        ]
        self.starts = 0
        self._stack = contextlib.ExitStack()
        self._pid = 0

    def start(self) -> None:
        """Start a bridge and wait for its ready line (RuntimeError if it does not print one)."""
        stderr = self._stack.enter_context(self.stderr_path.open("a"))
        self._pid = self._stack.enter_context(ready_child(self.argv, f"bridge ready {ROBOT_ID} sim", stderr=stderr)).pid
        self.starts += 1

    def kill_and_restart(self, down_s: float) -> None:
        """SIGKILL the bridge, leave the endpoint dead for `down_s` seconds, start a new bridge on it."""
        os.kill(self._pid, signal.SIGKILL)
        self._stack.close()  # reaps the killed bridge
        time.sleep(down_s)
        self.start()

    def pause(self, paused_s: float) -> None:
        """Stop the bridge (SIGSTOP) for `paused_s` seconds, then let it go on (SIGCONT)."""
        os.kill(self._pid, signal.SIGSTOP)
        try:
            time.sleep(paused_s)
        finally:
            os.kill(self._pid, signal.SIGCONT)

    def close(self) -> None:
        """Stop the bridge (SIGTERM, then SIGKILL)."""
        self._stack.close()

    def tracebacks(self) -> list[str]:
        """The last line of each Python traceback the bridges wrote to stderr."""
        if not self.stderr_path.exists():
            return []
        lines, found, inside = self.stderr_path.read_text(errors="replace").splitlines(), [], False
        for line in lines:
            if line.startswith("Traceback"):
                inside = True
            elif inside and line and not line.startswith(" "):
                found.append(line)
                inside = False
        return found
