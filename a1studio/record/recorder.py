"""`Recorder`: what the control loop records through, fed at tick boundaries, written by another process.

The loop calls `tick` (through `ClosedLoop.recorder`) right after each
exchange: every `every_ticks`-th tick is copied into a preallocated row of
a shared-memory ring (`ring.TickRing`, one `np.concatenate` into the slot),
and the writer process (`sink`) encodes and writes it, so recording never
holds the control loop's interpreter lock for more than the copy. Inputs
(`input`: what `a1studio resim` replays) and events (`event`) are rare and
go through a queue. Nothing here blocks the loop: a ring the writer cannot
keep up with drops rows and says so (`/events/recorder`, the summary).

Times: a message's log time is the session's tick times the tick period
(`dt_s`), so it grows strictly even across a simulation reset; the
simulation's own clock is the `sim_time_s` column of `/loop`.
"""

from __future__ import annotations

import dataclasses
import json
import queue
import subprocess
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from a1studio.record import sink
from a1studio.record.capture import StringTable, fill_row, tick_parts
from a1studio.record.channels import ROW_WIDTH
from a1studio.record.ring import TickRing

if TYPE_CHECKING:
    from a1studio.loop import ClosedLoop

START_TIMEOUT_S = 60.0
CLOSE_TIMEOUT_S = 300.0


class RecordError(RuntimeError):
    """The recording could not start or finish (one line: what and where)."""


@dataclass(frozen=True)
class RecordConfig:
    """Where to record: the MCAP file (None: live only), every how many ticks, the live Foxglove server (port 0:
    any free port, None: none), the size at which a file rotates into the next part [bytes], the ring's rows."""

    path: Path | None = None
    every_ticks: int = 1
    foxglove_port: int | None = None
    foxglove_host: str = "127.0.0.1"
    max_file_bytes: int | None = None
    ring_rows: int = 16384

    def validate(self) -> None:
        """Raise ValueError naming the flag of a bad setting."""
        if self.every_ticks < 1:
            raise ValueError(f"--record-every: expected a whole number >= 1, got {self.every_ticks}")
        if self.path is None and self.foxglove_port is None:
            raise ValueError("recorder: nothing to record to (no file and no live server)")


class Recorder:
    """One recording (see module docstring); `close` finishes the file and returns the writer's summary."""

    def __init__(self, config: RecordConfig, header: dict, dt_s: float,
                 attachments: tuple[tuple[str, str, bytes], ...] = (), start_tick: int = 0):
        config.validate()
        self.config = config
        self.every = int(config.every_ticks)
        self.dt_ns = int(round(dt_s * 1e9))
        self.command_source = "start"  # who set the operator command last (the session keeps it)
        self.ring = TickRing(config.ring_rows, ROW_WIDTH)
        self._seq = 0
        self._dropped_seen = 0
        self._outbox: queue.SimpleQueue = queue.SimpleQueue()  # to the writer, sent by `_send_thread`
        self._replies: queue.SimpleQueue = queue.SimpleQueue()
        self.strings = StringTable(lambda code, text: self._outbox.put(("string", code, text)))
        sink_config = sink.SinkConfig(
            path=str(config.path) if config.path is not None else None, dt_ns=self.dt_ns, header=header,
            ring_name=self.ring.name, ring_capacity=self.ring.capacity, ring_width=ROW_WIDTH,
            foxglove_host=config.foxglove_host, foxglove_port=config.foxglove_port,
            max_file_bytes=config.max_file_bytes, attachments=attachments,
            start_log_time_ns=start_tick * self.dt_ns)
        self._process = subprocess.Popen([sys.executable, "-m", "a1studio.record.sink"], stdin=subprocess.PIPE,
                                         stdout=subprocess.PIPE)
        assert self._process.stdin is not None and self._process.stdout is not None
        sink.write_frame(self._process.stdin, dataclasses.asdict(sink_config))
        self._reader = threading.Thread(target=self._read_replies, name="a1studio-recorder-replies", daemon=True)
        self._reader.start()
        self._sender = threading.Thread(target=self._send, name="a1studio-recorder-events", daemon=True)
        self._sender.start()
        self.foxglove_port: int | None = None
        self.summary: dict | None = None
        reply = self._reply(START_TIMEOUT_S)
        if reply[0] != "ready":
            self._stop_process()
            where = config.path if config.path is not None else f"foxglove port {config.foxglove_port}"
            raise RecordError(f"recording to {where} failed: {reply[1]}")
        self.foxglove_port = reply[1]["port"]

    @property
    def path(self) -> Path | None:
        """The first file of the recording."""
        return self.config.path

    # -- the loop thread -------------------------------------------------------------------
    def tick(self, loop: ClosedLoop, armed: bool) -> None:
        """Capture the tick `loop` just advanced (every `every_ticks`-th)."""
        if loop.counters.ticks % self.every:
            return
        row = self.ring.slot()
        if row is None:
            return
        fill_row(row, tick_parts(loop, armed, self.command_source, self.strings))
        self.ring.publish()

    def write_parts(self, tick: int, parts: list) -> None:
        """Record one row given as parts in `CAPTURE_FIELDS` order (`capture.parts_from`), every `every_ticks`-th
        tick: for what is not a control loop (the bridge)."""
        if tick % self.every:
            return
        row = self.ring.slot()
        if row is not None:
            fill_row(row, parts)
            self.ring.publish()

    def input(self, tick: int, kind: str, data: dict, seq: int | None = None) -> None:
        """A timed input the loop took at the boundary before tick `tick` (`seq`: its place among the run's inputs;
        default: the next)."""
        self._seq = self._seq + 1 if seq is None else int(seq)
        self.event("/inputs", tick, {"seq": self._seq, "kind": kind, "data": data})

    def event(self, topic: str, tick: int, data: dict) -> None:
        """An event at the boundary before tick `tick` on one of `channels.EVENT_CHANNELS`."""
        self._outbox.put(("event", topic, tick * self.dt_ns, {"tick": tick} | data))
        dropped = self.ring.dropped
        if dropped != self._dropped_seen:
            self._dropped_seen = dropped
            self._outbox.put(("event", "/events/recorder", tick * self.dt_ns,
                              {"tick": tick, "text": f"the writer fell behind: {dropped} tick(s) not recorded"}))

    # -- finishing ---------------------------------------------------------------------------
    def close(self, result: dict | None = None, timeout_s: float = CLOSE_TIMEOUT_S) -> dict:
        """Write what is left (and `result` as the file's `a1studio.result` metadata), finish the file and return
        the writer's summary: ticks, events per channel, parts, dropped ticks (or `error`)."""
        if self.summary is not None:
            return self.summary
        self.ring.close_for_writing()
        self._outbox.put(("close", result))
        self._outbox.put(None)  # the sender's end
        reply = self._reply(timeout_s)
        self.summary = reply[1] if reply[0] == "done" else {"error": str(reply[1]), "dropped": self.ring.dropped}
        self._stop_process()
        return self.summary

    # -- the writer process's pipes ----------------------------------------------------------
    def _send(self) -> None:
        stdin = self._process.stdin
        assert stdin is not None
        try:
            while (message := self._outbox.get()) is not None:
                sink.write_frame(stdin, message)
        except (BrokenPipeError, OSError, ValueError):
            pass  # the writer is gone: close() reports it
        finally:
            try:
                stdin.close()
            except OSError:
                pass

    def _read_replies(self) -> None:
        stdout = self._process.stdout
        assert stdout is not None
        for line in stdout:
            try:
                self._replies.put(json.loads(line))
            except json.JSONDecodeError:
                continue
        self._replies.put(["failed", f"the writer process ended (exit code {self._process.wait()})"])

    def _reply(self, timeout_s: float) -> tuple[str, Any]:
        try:
            kind, body = self._replies.get(timeout=timeout_s)
        except queue.Empty:
            return "failed", f"the writer did not answer within {timeout_s:g} s"
        return str(kind), body

    def _stop_process(self) -> None:
        self._outbox.put(None)
        self._sender.join(5.0)
        try:
            self._process.wait(10.0)
        except subprocess.TimeoutExpired:
            self._process.kill()
            self._process.wait(5.0)
        self._reader.join(5.0)
        if self._process.stdout is not None:
            self._process.stdout.close()
        self.ring.release()
