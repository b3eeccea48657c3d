"""`Recorder`: what the control loop records through, fed at tick boundaries, written by another process.

The loop calls `tick` (through `ClosedLoop.recorder`) right after each
exchange: every `every_ticks`-th tick is copied into a preallocated row of
a shared-memory ring (`ring.TickRing`, one `np.concatenate` into the slot),
and the writer process (`sink`) encodes and writes it, so recording never
holds the control loop's interpreter lock for more than the copy. Inputs
(`input`: what `a1studio resim` replays) and events (`event`) are rare and
go through a queue.

Two kinds of producer (`RecordConfig.real_time`). A real-time loop (the
paced studio, the bridge) comes first: its writer runs at a lower CPU
priority (`REAL_TIME_WRITER_NICE`), so on a busy machine the loop keeps its
core and the ring absorbs the writer's lag; when the writer falls a whole
ring behind, ticks are dropped and said so (`/events/recorder`, the
summary), the loop never waits. A headless run (a scenario, a resim, an
unpaced session) comes out complete: its writer runs at the caller's
priority and a full ring makes the loop wait for it.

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
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from a1studio.record import sink
from a1studio.record.capture import StringTable, fill_row
from a1studio.record.channels import ROW_WIDTH
from a1studio.record.ring import TickRing

if TYPE_CHECKING:
    from a1studio.loop import ClosedLoop

START_TIMEOUT_S = 60.0
FULL_WAIT_S = 0.001  # a headless loop polls a full ring this often
REAL_TIME_WRITER_NICE = 10  # the writer of a real-time loop yields the CPU to it (and to the page)
CLOSE_TIMEOUT_S = 300.0


class RecordError(RuntimeError):
    """The recording could not start or finish (one line: what and where)."""


@dataclass(frozen=True)
class RecordConfig:
    """Where to record: the MCAP file (None: live only), every how many ticks, the live Foxglove server (port 0:
    any free port, None: none), the size at which a file rotates into the next part [bytes], the ring's rows,
    and whether the producer is a real-time loop (see the module docstring)."""

    path: Path | None = None
    every_ticks: int = 1
    foxglove_port: int | None = None
    foxglove_host: str = "127.0.0.1"
    max_file_bytes: int | None = None
    ring_rows: int = 16384
    real_time: bool = False

    def validate(self) -> None:
        """Raise ValueError naming the flag of a bad setting."""
        if self.every_ticks < 1:
            raise ValueError(f"--record-every: expected a whole number >= 1, got {self.every_ticks}")
        if self.path is None and self.foxglove_port is None:
            raise ValueError("recorder: nothing to record to (no file and no live server)")


class Recorder:
    """One recording (see module docstring); `close` finishes the file and returns the writer's summary."""

    def __init__(
        self,
        config: RecordConfig,
        header: dict,
        dt_s: float,
        attachments: tuple[tuple[str, str, bytes], ...] = (),
        start_tick: int = 0,
    ):
        config.validate()
        self.config = config
        self.every = int(config.every_ticks)
        self.dt_ns = int(round(dt_s * 1e9))
        self.command_source = "start"  # who set the operator command last (the session keeps it)
        self.ring = TickRing(config.ring_rows, ROW_WIDTH)
        self._seq = 0
        self._dropping = False  # the ring is full and ticks are being dropped
        self._outbox: queue.SimpleQueue = queue.SimpleQueue()  # to the writer, sent by `_send_thread`
        self._replies: queue.SimpleQueue = queue.SimpleQueue()
        self.strings = StringTable(lambda code, text: self._outbox.put(("string", code, text)))
        self._capture: Any = None  # `loop_capture.capture_tick`, imported by the first `tick` (a bridge never
        # ticks: it records without numba)
        sink_config = sink.SinkConfig(
            path=str(config.path) if config.path is not None else None,
            dt_ns=self.dt_ns,
            header=header,
            ring_name=self.ring.name,
            ring_capacity=self.ring.capacity,
            ring_width=ROW_WIDTH,
            foxglove_host=config.foxglove_host,
            foxglove_port=config.foxglove_port,
            max_file_bytes=config.max_file_bytes,
            attachments=attachments,
            nice=REAL_TIME_WRITER_NICE if config.real_time else 0,
            start_log_time_ns=start_tick * self.dt_ns,
        )
        self._process = subprocess.Popen(
            [sys.executable, "-m", "a1studio.record.sink"], stdin=subprocess.PIPE, stdout=subprocess.PIPE
        )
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
        tick = loop.counters.ticks
        if tick % self.every:
            return
        row = self.ring.slot()
        if row is None or self._dropping:
            row = self._slot(tick)
        if row is not None:
            if self._capture is None:
                from a1studio.record.loop_capture import capture_tick

                self._capture = capture_tick
            self._capture(row, loop, armed, self.command_source, self.strings)
            self.ring.publish()

    def write_parts(self, tick: int, parts: list) -> None:
        """Record one row given as parts in `CAPTURE_FIELDS` order (`capture.parts_from`), every `every_ticks`-th
        tick: for what is not a control loop (the bridge)."""
        if tick % self.every:
            return
        row = self._slot(tick)
        if row is not None:
            fill_row(row, parts)
            self.ring.publish()

    def _slot(self, tick: int) -> np.ndarray | None:
        """The ring's row for `tick`; when it is full, wait for the writer (headless, while it runs) or drop
        the tick (the first and the last dropped tick of a run of them are said on `/events/recorder`)."""
        row = self.ring.slot()
        while row is None and not self.config.real_time and self._process.poll() is None:
            time.sleep(FULL_WAIT_S)
            row = self.ring.slot()
        if row is None:
            self.ring.drop()
            if not self._dropping:
                self._dropping = True
                self._recorder_event(tick, f"the writer fell behind: ticks from {tick} on are not recorded")
        elif self._dropping:
            self._dropping = False
            self._recorder_event(tick, f"recording again from tick {tick} ({self.ring.dropped} tick(s) dropped so far)")
        return row

    def _recorder_event(self, tick: int, text: str) -> None:
        self._outbox.put(("event", "/events/recorder", tick * self.dt_ns, {"tick": tick, "text": text}))

    def input(self, tick: int, kind: str, data: dict, seq: int | None = None) -> None:
        """A timed input the loop took at the boundary before tick `tick` (`seq`: its place among the run's inputs;
        default: the next)."""
        self._seq = self._seq + 1 if seq is None else int(seq)
        self.event("/inputs", tick, {"seq": self._seq, "kind": kind, "data": data})

    def event(self, topic: str, tick: int, data: dict) -> None:
        """An event at the boundary before tick `tick` on one of `channels.EVENT_CHANNELS`."""
        self._outbox.put(("event", topic, tick * self.dt_ns, {"tick": tick} | data))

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
