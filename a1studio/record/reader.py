"""Reading a recording back with the `mcap` reader: header, channels, tables, events.

One sequential pass over the file (`mcap.stream_reader.StreamReader`, chunk
CRCs checked) counts every channel's messages and bytes and decodes the
topics asked for. A file that is truncated or corrupt raises
`RecordingError` with one line naming the file and the byte offset where
reading stopped (the end of the last record read whole).

Tables (`Recording.table`) are columns by name: a tick channel's columns
are its `channels.CAPTURE_COLUMNS` names (pose channels included: position
and quaternion columns), plus `log_time_s`; other channels are flattened
(`a.b.0.c`).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
from mcap.records import Attachment, Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from a1studio.record.channels import (
    EVENT_CHANNELS,
    FRAME_TRANSFORMS,
    POSE_IN_FRAME,
    RESULT_METADATA,
    RUN_METADATA,
    STRING_COLUMNS,
    TICK_CHANNEL_BY_TOPIC,
    pose_columns,
)
from a1studio.record.header import FORMAT

EVENT_TOPICS = tuple(t for t in EVENT_CHANNELS if t != "/inputs")
_DECODER = msgspec.json.Decoder()


class RecordingError(ValueError):
    """A recording that cannot be read (one line: the file, the offset, what is wrong)."""


@dataclass
class ChannelStats:
    """One channel of a file: schema name, message count, message bytes, first and last log time [ns]."""

    topic: str
    schema: str
    messages: int = 0
    bytes: int = 0
    first_ns: int | None = None
    last_ns: int | None = None
    increasing: bool = True  # log times strictly increasing


@dataclass
class Table:
    """A channel's messages as columns: `log_time_s` and one array (numbers) or list (text) per field."""

    log_time_s: np.ndarray
    columns: dict[str, Any]

    def __len__(self) -> int:
        return len(self.log_time_s)

    def __getitem__(self, name: str) -> Any:
        return self.columns[name]


@dataclass
class Recording:
    """A recording read back (see module docstring)."""

    path: Path
    header: dict
    result: dict | None
    channels: dict[str, ChannelStats]
    attachments: dict[str, bytes]
    messages: dict[str, list[tuple[int, Any]]] = field(default_factory=dict)  # decoded, for the topics asked
    size_bytes: int = 0

    @property
    def dt_s(self) -> float:
        """The tick period [s]."""
        return float(self.header["dt_s"])

    @property
    def duration_s(self) -> float:
        """From the first to the last message [s]."""
        firsts = [c.first_ns for c in self.channels.values() if c.first_ns is not None]
        lasts = [c.last_ns for c in self.channels.values() if c.last_ns is not None]
        return (max(lasts) - min(firsts)) / 1e9 if firsts else 0.0

    def counts(self) -> dict[str, int]:
        """{topic: messages}."""
        return {t: c.messages for t, c in self.channels.items()}

    def decoded(self, topic: str) -> list[tuple[int, Any]]:
        """The decoded messages of `topic` (one that was read), [(log_time_ns, message)]."""
        if topic not in self.messages:
            raise KeyError(f"{self.path.name}: topic {topic!r} was not read (or is not in the file)")
        return self.messages[topic]

    def table(self, topic: str) -> Table:
        """The columns of `topic` (see module docstring)."""
        messages = self.decoded(topic)
        times = np.array([t for t, _ in messages], dtype=np.int64) / 1e9
        channel = TICK_CHANNEL_BY_TOPIC.get(topic)
        if channel is not None and channel.schema == POSE_IN_FRAME:
            rows = [_pose_row(m) for _, m in messages]
            names = pose_columns(channel)["position"] + pose_columns(channel)["orientation"]
        elif channel is not None and channel.schema != FRAME_TRANSFORMS:
            names = channel.columns
            rows = [[m.get(c) for c in names] for _, m in messages]
        else:
            flat = [flatten(m) for _, m in messages]
            names = tuple(dict.fromkeys(k for row in flat for k in row))
            rows = [[row.get(k) for k in names] for row in flat]
        return Table(times, {name: _column([r[i] for r in rows], name) for i, name in enumerate(names)})

    def events(self) -> list[dict]:
        """Every event of the `/events/*` channels read, in time order: {t_s, channel, ...fields}."""
        found = [
            {"t_s": t / 1e9, "channel": topic} | m for topic in EVENT_TOPICS for t, m in self.messages.get(topic, [])
        ]
        return sorted(found, key=lambda e: (e["t_s"], e.get("tick", 0)))

    def inputs(self) -> list[dict]:
        """The timed inputs of `/inputs` (after those the header holds from before the recording), in order."""
        recorded = [m for _, m in self.messages.get("/inputs", [])]
        return list(self.header.get("inputs_before", [])) + sorted(recorded, key=lambda m: m["seq"])


def _pose_row(message: dict) -> list:
    p, q = message["pose"]["position"], message["pose"]["orientation"]
    return [p["x"], p["y"], p["z"], q["w"], q["x"], q["y"], q["z"]]


def _column(values: list, name: str) -> Any:
    if name in STRING_COLUMNS or any(isinstance(v, str) for v in values):
        return values
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def flatten(message: Any, prefix: str = "") -> dict[str, Any]:
    """A JSON message as {dotted.path: scalar} (arrays by index)."""
    if isinstance(message, dict):
        out: dict[str, Any] = {}
        for key, value in message.items():
            out |= flatten(value, f"{prefix}{key}.")
        return out
    if isinstance(message, list):
        out = {}
        for i, value in enumerate(message):
            out |= flatten(value, f"{prefix}{i}.")
        return out
    return {prefix[:-1]: message}


class _Offsets:
    """The byte offset of the end of the last record read whole."""

    def __init__(self) -> None:
        self.good = 0


def read_recording(path: str | Path, topics: Iterable[str] | None = (), every_ns: int | None = None) -> Recording:
    """Read `path` in one pass: every channel's stats, the header, attachments, and the messages of `topics`
    decoded (None: every topic; `every_ns`: of the tick channels keep only the messages whose log time is a
    multiple of it, so a thinned recording stays on round times; events are all kept). Raises RecordingError."""
    path = Path(path)
    wanted = None if topics is None else set(topics)
    if not path.is_file():
        raise RecordingError(f"{path}: no such file")
    offsets = _Offsets()
    with path.open("rb") as f:
        try:
            recording = _read(path, f, wanted, every_ns, offsets)
        except RecordingError:
            raise
        except Exception as err:  # the mcap reader's errors, zstd, struct, JSON: one line with the offset
            what = str(err) or type(err).__name__
            kind = "truncated" if type(err).__name__ == "EndOfFile" else "corrupt"
            raise RecordingError(
                f"{path}: {kind} MCAP file at byte {offsets.good} (of {path.stat().st_size}): {what}"
            ) from None
    return recording


def _read(path: Path, f: Any, wanted: set[str] | None, every_ns: int | None, offsets: _Offsets) -> Recording:
    schemas: dict[int, str] = {}
    by_id: dict[int, ChannelStats] = {}
    metadata: dict[str, dict[str, str]] = {}
    attachments: dict[str, bytes] = {}
    messages: dict[str, list[tuple[int, Any]]] = {}
    for record in StreamReader(f, validate_crcs=True).records:
        offsets.good = f.tell()
        if isinstance(record, Message):
            stats = by_id[record.channel_id]
            if stats.last_ns is not None and record.log_time <= stats.last_ns:
                stats.increasing = False
            stats.messages += 1
            stats.bytes += len(record.data)
            stats.first_ns = record.log_time if stats.first_ns is None else stats.first_ns
            stats.last_ns = record.log_time
            if wanted is None or stats.topic in wanted:
                if every_ns is None or stats.topic not in TICK_CHANNEL_BY_TOPIC or record.log_time % every_ns == 0:
                    messages.setdefault(stats.topic, []).append((record.log_time, _decode(record, stats)))
        elif isinstance(record, Schema):
            schemas[record.id] = record.name
        elif isinstance(record, Channel):
            if record.id not in by_id:
                by_id[record.id] = ChannelStats(record.topic, schemas.get(record.schema_id, ""))
        elif isinstance(record, Metadata):
            metadata.setdefault(record.name, dict(record.metadata))
        elif isinstance(record, Attachment):
            attachments[record.name] = bytes(record.data)
    if RUN_METADATA not in metadata:
        raise RecordingError(f"{path}: not an a1studio recording (no {RUN_METADATA} metadata)")
    header = json.loads(metadata[RUN_METADATA]["header"])
    if header.get("format") != FORMAT:
        raise RecordingError(f"{path}: not an a1studio recording (format {header.get('format')!r})")
    result = json.loads(metadata[RESULT_METADATA]["result"]) if RESULT_METADATA in metadata else None
    channels = {s.topic: s for s in by_id.values()}
    for topic in channels:
        if wanted is None or topic in wanted:
            messages.setdefault(topic, [])
    return Recording(path, header, result, channels, attachments, messages, path.stat().st_size)


def _decode(record: Message, stats: ChannelStats) -> Any:
    try:
        return _DECODER.decode(record.data)
    except msgspec.DecodeError as err:
        raise ValueError(f"message on {stats.topic} at {record.log_time / 1e9:.6f} s is not JSON ({err})") from None
