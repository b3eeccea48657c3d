"""The writer process: tick rows and events in, MCAP file (and a live Foxglove websocket) out.

It runs in its own process (`python -m a1studio.record.sink`, started by
`recorder.Recorder`, so it never re-imports the caller's main module) so encoding and
writing never hold the control loop's interpreter lock. It reads rows from
the shared `TickRing` and events from a queue, encodes them (`encode`) and
logs them through foxglove-sdk to every sink of one context: the MCAP file
(zstd chunks) and, with `foxglove_port`, a Foxglove websocket server that
streams the same channels live. A file that grows past `max_file_bytes` is
finished and the recording goes on in the next part (`NAME.part2.mcap`, ...),
each part with the run header and, in its `inputs_before`, every input
logged in the parts before it, so each part re-simulates on its own (rotation).

Messages from the producer, on stdin as frames (4-byte little-endian length,
msgpack): first the `SinkConfig` fields, then ("event", topic, log_time_ns,
dict), ("string", code, text), ("close", result dict or None). To the
producer, one JSON line each on stdout: ["ready", {"port": ...}] or
["failed", text] at start, ["done", summary] at the end.
A producer that dies (its end of stdin closes without "close") still gets
its file finished, with every row and event it had handed over.
"""

from __future__ import annotations

import json
import os
import queue
import sys
import threading
import time
from dataclasses import dataclass, field
from multiprocessing import resource_tracker
from pathlib import Path
from typing import IO, Any

import msgspec

from a1studio.record.channels import (
    CAPTURE_COLUMNS,
    EVENT_CHANNELS,
    RESULT_METADATA,
    RUN_METADATA,
    RUN_TOPIC,
    STRING_COLUMNS,
    TICK_CHANNELS,
    event_schema_json,
    schema_json,
)
from a1studio.record.encode import TickEncoder, encode_event
from a1studio.record.ring import TickRing

TICK_COLUMN = CAPTURE_COLUMNS.index("tick")
STRING_INDEX = [CAPTURE_COLUMNS.index(c) for c in sorted(STRING_COLUMNS)]
POLL_S = 0.005
STRING_WAIT_S = 2.0


@dataclass(frozen=True)
class SinkConfig:
    """What the writer process writes: the file (None: live only), the live server, the header, the ring."""

    path: str | None
    dt_ns: int
    header: dict
    ring_name: str
    ring_capacity: int
    ring_width: int
    foxglove_host: str = "127.0.0.1"
    foxglove_port: int | None = None  # 0: any free port
    max_file_bytes: int | None = None
    attachments: tuple[tuple[str, str, bytes], ...] = ()  # (name, media type, data)
    start_log_time_ns: int = 0
    nice: int = 0  # lower the writer's CPU priority by this much (a real-time producer's)


@dataclass
class _Counts:
    messages: dict[str, int] = field(default_factory=dict)
    ticks: int = 0
    bad_rows: int = 0
    parts: list[str] = field(default_factory=list)


class _Writer:
    def __init__(self, config: SinkConfig):
        import foxglove
        from foxglove.mcap import MCAPWriteOptions

        self.foxglove, self.options = foxglove, MCAPWriteOptions
        self.config = config
        self.context = foxglove.Context()
        self.counts = _Counts()
        self.mcap: Any = None
        self.server: Any = None
        self.part = 1
        self.encoder = TickEncoder()
        self.last_log_time_ns = config.start_log_time_ns
        self.inputs: list[dict] = []  # the `/inputs` logged so far (the next part's header keeps them)
        schema = foxglove.Schema
        self.tick_channels = [
            foxglove.Channel(
                ch.topic,
                schema=schema(name=ch.schema_name, encoding="jsonschema", data=schema_json(ch)),
                message_encoding="json",
                context=self.context,
            )
            for ch in TICK_CHANNELS
        ]
        # a row logs a dozen messages: the SDK's own log, without its wrapper's checks (the messages are bytes)
        self.tick_logs = [channel.base.log for channel in self.tick_channels]
        self.event_channels = {
            topic: foxglove.Channel(
                topic,
                schema=schema(
                    name="a1studio" + topic.replace("/", "."), encoding="jsonschema", data=event_schema_json(topic)
                ),
                message_encoding="json",
                context=self.context,
            )
            for topic in EVENT_CHANNELS
        }
        self.run_channel = foxglove.Channel(RUN_TOPIC, message_encoding="json", context=self.context)
        if config.path is not None:
            self._open(Path(config.path))
        if config.foxglove_port is not None:
            self.server = foxglove.start_server(
                name="a1studio", host=config.foxglove_host, port=config.foxglove_port, context=self.context
            )

    def _open(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.mcap = self.foxglove.open_mcap(
            str(path),
            allow_overwrite=True,
            context=self.context,
            writer_options=self.options(compression_threads=0, compression_level=1),
        )
        header = self.config.header | {"part": self.part}
        if self.part > 1:  # a part re-simulates on its own: it holds every input since the run started
            header["inputs_before"] = list(self.config.header.get("inputs_before", [])) + self.inputs
        self.mcap.write_metadata(RUN_METADATA, {"header": json.dumps(header)})
        for name, media_type, data in self.config.attachments:
            self.mcap.attach(log_time=0, create_time=0, name=name, media_type=media_type, data=data)
        self.run_channel.log(json.dumps(header).encode(), log_time=self.config.start_log_time_ns)
        self.path = path
        self.counts.parts.append(str(path))

    def _rotate(self) -> None:
        max_bytes = self.config.max_file_bytes
        if self.mcap is None or max_bytes is None or self.path.stat().st_size < max_bytes:
            return
        self.mcap.close()
        self.part += 1
        base, previous = Path(self.config.path or ""), self.path.name
        self._open(base.with_name(f"{base.stem}.part{self.part}{base.suffix}"))
        self.log_event(
            "/events/recorder",
            self.last_log_time_ns,
            {
                "tick": self.last_log_time_ns // self.config.dt_ns,
                "text": f"part {self.part}: the recording goes on from {previous}",
            },
        )

    def log_event(self, topic: str, log_time_ns: int, data: dict) -> None:
        self.event_channels[topic].log(encode_event(data), log_time=log_time_ns)
        if topic == "/inputs":
            self.inputs.append(data)
        self.counts.messages[topic] = self.counts.messages.get(topic, 0) + 1

    def log_row(self, row: list[float]) -> None:
        log_time_ns = int(round(row[TICK_COLUMN])) * self.config.dt_ns
        for log, message in zip(self.tick_logs, self.encoder.encode(row, log_time_ns), strict=True):
            log(message, log_time_ns, None)
        self.counts.ticks += 1
        self.last_log_time_ns = log_time_ns

    def finish(self, result: dict | None) -> dict:
        if self.mcap is not None:
            if result is not None:
                self.mcap.write_metadata(RESULT_METADATA, {"result": json.dumps(result)})
            self.mcap.close()
        if self.server is not None:
            self.server.stop()
        return {
            "ticks": self.counts.ticks,
            "events": dict(self.counts.messages),
            "parts": self.counts.parts,
            "bad_rows": self.counts.bad_rows,
            "writer_cpu_s": time.process_time(),
        }


def write_frame(stream: IO[bytes], message: object) -> None:
    """One frame on a pipe: 4-byte little-endian length, then msgpack."""
    data = msgspec.msgpack.encode(message)
    stream.write(len(data).to_bytes(4, "little") + data)
    stream.flush()


def read_frame(stream: IO[bytes]) -> Any:
    """The next frame's message, or None at the end of the stream."""
    size = stream.read(4)
    if len(size) < 4:
        return None
    return msgspec.msgpack.decode(stream.read(int.from_bytes(size, "little")))


def _reply(message: list) -> None:
    try:
        sys.stdout.write(json.dumps(message) + "\n")
        sys.stdout.flush()
    except BrokenPipeError:
        pass  # the producer is gone: the file is finished all the same


def _read_messages(stream: IO[bytes], into: queue.Queue, ended: threading.Event) -> None:
    while (message := read_frame(stream)) is not None:
        into.put(message)
    ended.set()  # the producer closed its end (or died): nothing more comes, finish what there is
    into.put(["close", None])


def main() -> None:
    """The writer process (see module docstring)."""
    fields = read_frame(sys.stdin.buffer)
    fields["attachments"] = tuple(tuple(a) for a in fields["attachments"])
    config = SinkConfig(**fields)
    if config.nice and hasattr(os, "nice"):  # POSIX
        os.nice(config.nice)
    events: queue.Queue = queue.Queue()
    producer_gone = threading.Event()
    threading.Thread(target=_read_messages, args=(sys.stdin.buffer, events, producer_gone), daemon=True).start()
    ring = TickRing(config.ring_capacity, config.ring_width, name=config.ring_name)
    resource_tracker.unregister(ring.shm._name, "shared_memory")  # type: ignore[attr-defined]  # the producer owns the block
    try:
        writer = _Writer(config)
    except Exception as err:  # a bad path, a taken port: told to the producer in one line
        _reply(["failed", f"{type(err).__name__}: {err}"])
        ring.release()
        return
    _reply(["ready", {"port": writer.server.port if writer.server is not None else None}])
    result: dict | None = None
    closing = False
    last_tick = -1
    try:
        while True:
            closing, result = _drain(events, writer, closing, result, block_s=0.0)
            first, written = ring.pending()
            for number in range(first, written):
                row = ring.row(number)
                deadline = time.monotonic() + STRING_WAIT_S  # a new string is queued before its row
                while _missing_strings(row, writer) and time.monotonic() < deadline:
                    closing, result = _drain(events, writer, closing, result, block_s=0.05)
                tick = int(round(row[TICK_COLUMN]))
                if tick <= last_tick:
                    writer.counts.bad_rows += 1
                    continue
                last_tick = tick
                writer.log_row(row)
            ring.consumed(written)
            writer._rotate()
            no_more_rows = ring.closed or producer_gone.is_set()  # a producer that died never closes the ring
            if closing and no_more_rows and ring.pending()[0] == ring.pending()[1]:
                break
            if written == first:
                time.sleep(POLL_S)
        summary = writer.finish(result) | {"dropped": ring.dropped}
        _reply(["done", summary])
    except Exception as err:
        _reply(["failed", f"{type(err).__name__}: {err}"])
    finally:
        ring.release()


def _missing_strings(row: list[float], writer: _Writer) -> bool:
    return any(int(row[i]) not in writer.encoder.strings for i in STRING_INDEX)


def _drain(
    events: queue.Queue, writer: _Writer, closing: bool, result: dict | None, block_s: float
) -> tuple[bool, dict | None]:
    """Take every queued message (waiting up to `block_s` for the first); returns (closing, result)."""
    timeout: float | None = block_s if block_s > 0 else None
    while True:
        try:
            item = events.get(timeout=timeout) if timeout else events.get_nowait()
        except queue.Empty:
            return closing, result
        timeout = None
        kind = item[0]
        if kind == "event":
            writer.log_event(item[1], item[2], item[3])
        elif kind == "string":
            writer.encoder.strings[int(item[1])] = str(item[2])
        elif kind == "close":
            closing, result = True, item[1]


if __name__ == "__main__":
    main()
