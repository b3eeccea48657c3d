"""A session's timed inputs since its start, and the recording (if any) they and its events go to.

Every input the control loop takes at a tick boundary (a parameter change,
a push, the payload on or off, a reset, a reset of the adaptation, an arm,
the loop seeing it is disarmed or e-stopped) is kept here as
{tick, seq, kind, data}: a few hundred bytes each, so a recording started in
the middle of a session still holds everything needed to re-run the session
from its start (`header.inputs_before`). Only the control loop thread calls
`input`; `event` may come from any thread (messages).
"""

from __future__ import annotations

import threading

from a1studio.record.recorder import Recorder


class SessionLog:
    """The inputs so far and the attached recorder."""

    def __init__(self) -> None:
        self.inputs: list[dict] = []
        self.recorder: Recorder | None = None
        self._lock = threading.Lock()

    def input(self, tick: int, kind: str, data: dict) -> None:
        """Keep one input (and record it)."""
        seq = len(self.inputs) + 1
        self.inputs.append({"tick": int(tick), "seq": seq, "kind": kind, "data": data})
        recorder = self.recorder
        if recorder is not None:
            recorder.input(int(tick), kind, data, seq)

    def event(self, topic: str, tick: int, data: dict) -> None:
        """Record an event (nothing when not recording)."""
        with self._lock:
            recorder = self.recorder
            if recorder is not None:
                recorder.event(topic, int(tick), data)

    def attach(self, recorder: Recorder, inputs_in_header: int) -> None:
        """Start recording into `recorder`, whose header holds the first `inputs_in_header` inputs."""
        for entry in self.inputs[inputs_in_header:]:
            recorder.input(entry["tick"], entry["kind"], entry["data"], entry["seq"])
        with self._lock:
            self.recorder = recorder

    def detach(self) -> Recorder | None:
        """Stop recording; returns the recorder to close."""
        with self._lock:
            recorder, self.recorder = self.recorder, None
        return recorder
