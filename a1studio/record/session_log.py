"""A session's timed inputs since its start, and the recordings (if any) they, its ticks and its events go to.

Every input the control loop takes at a tick boundary (a parameter change,
a push, the payload on or off, a reset, a reset of the adaptation, an arm,
the loop seeing it is disarmed or e-stopped) is kept here as
{tick, seq, kind, data}, packed (msgpack, which keeps every float exactly:
a few hundred bytes each, a fourth of the same dicts; an hour of tuning or of
`a1studio soak` keeps thousands), so a recording started in the middle of a
session still holds everything needed to re-run the session from its start
(`header.inputs_before`). A session can have a few
recordings at once, by name: "file" (the MCAP recording) and "live" (the
Foxglove websocket). `tick` fans the loop's tick out to each. Only the
control loop thread calls `input` and `tick`; `event` may come from any
thread (messages).
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING

import msgspec

from a1studio.record.recorder import Recorder

if TYPE_CHECKING:
    from a1studio.loop import ClosedLoop

_PACK = msgspec.msgpack.Encoder().encode
_UNPACK = msgspec.msgpack.Decoder().decode


class SessionLog:
    """The inputs so far and the attached recorders (see module docstring)."""

    def __init__(self) -> None:
        self._packed: list[bytes] = []
        self.recorders: dict[str, Recorder] = {}
        self._lock = threading.Lock()

    def inputs(self, first: int = 0) -> list[dict]:
        """The inputs from the `first` on (0: since the start), as {tick, seq, kind, data}."""
        return [_UNPACK(entry) for entry in self._packed[first:]]

    def input(self, tick: int, kind: str, data: dict) -> None:
        """Keep one input (and record it)."""
        seq = len(self._packed) + 1
        self._packed.append(_PACK({"tick": int(tick), "seq": seq, "kind": kind, "data": data}))
        for recorder in list(self.recorders.values()):
            recorder.input(int(tick), kind, data, seq)

    def event(self, topic: str, tick: int, data: dict) -> None:
        """Record an event (nothing when not recording)."""
        with self._lock:
            for recorder in self.recorders.values():
                recorder.event(topic, int(tick), data)

    def tick(self, loop: ClosedLoop, armed: bool) -> None:
        """The loop's tick, to every recorder."""
        for recorder in self.recorders.values():
            recorder.tick(loop, armed)

    def set_command_source(self, source: str) -> None:
        """Who set the operator command last, for every recorder's `/command`."""
        for recorder in self.recorders.values():
            recorder.command_source = source

    def attach(self, name: str, recorder: Recorder, inputs_in_header: int) -> None:
        """Start recording into `recorder`, whose header holds the first `inputs_in_header` inputs."""
        for entry in self.inputs(inputs_in_header):
            recorder.input(entry["tick"], entry["kind"], entry["data"], entry["seq"])
        with self._lock:
            self.recorders = self.recorders | {name: recorder}

    def detach(self, name: str) -> Recorder | None:
        """Stop recording into `name`; returns its recorder to close."""
        with self._lock:
            recorder = self.recorders.get(name)
            self.recorders = {k: v for k, v in self.recorders.items() if k != name}
        return recorder
