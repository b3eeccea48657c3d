"""Rows and events to message bytes (the writer process's side of `channels`).

A tick row becomes one JSON message per `TICK_CHANNELS` entry: a flat
object {column: value} (string columns decoded through the string table),
or a Foxglove pose message. Floats are written with the shortest text that
reads back to the same double, so a recording round-trips exactly.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Sequence

import msgspec

from a1studio.record.channels import (
    COLUMN_INDEX,
    FRAME_TRANSFORMS,
    POSE_IN_FRAME,
    STRING_COLUMNS,
    TICK_CHANNELS,
    TickChannel,
)

_ENCODER = msgspec.json.Encoder()


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None  # JSON has no NaN: null


def _stamp(log_time_ns: int) -> dict:
    return {"sec": log_time_ns // 1_000_000_000, "nsec": log_time_ns % 1_000_000_000}


def _pose(v: Sequence[float], at: int) -> dict:
    return {
        "position": {"x": v[at], "y": v[at + 1], "z": v[at + 2]},
        "orientation": {"x": v[at + 4], "y": v[at + 5], "z": v[at + 6], "w": v[at + 3]},
    }


def _transform(stamp: dict, child: str, v: Sequence[float], at: int) -> dict:
    pose = _pose(v, at)
    return {
        "timestamp": stamp,
        "parent_frame_id": "world",
        "child_frame_id": child,
        "translation": pose["position"],
        "rotation": pose["orientation"],
    }


class TickEncoder:
    """Encodes whole rows; `strings` is the recording's string table (code -> text), grown by the producer.

    A flat channel's message is one `msgspec.Struct` made positionally from the row's values (a struct type per
    channel, its fields the channel's columns): the same JSON object as {column: value}, without building a
    dict per message. msgspec writes a number that is not finite as null."""

    def __init__(self, channels: tuple[TickChannel, ...] = TICK_CHANNELS):
        self.channels = channels
        self.strings: dict[int, str] = {}
        self._pick: list[Callable[[Sequence[float]], tuple]] = [
            _picker([COLUMN_INDEX[c] for c in ch.columns]) for ch in channels
        ]
        self._strings_at = [[i for i, c in enumerate(ch.columns) if c in STRING_COLUMNS] for ch in channels]
        self._structs = [
            msgspec.defstruct("a1studio" + ch.topic.replace("/", "_"), list(ch.columns)) for ch in channels
        ]

    def encode(self, row: Sequence[float], log_time_ns: int) -> list[bytes]:
        """One message per channel, in `channels` order."""
        out = []
        stamp = _stamp(log_time_ns)
        for channel, pick, strings_at, struct in zip(
            self.channels, self._pick, self._strings_at, self._structs, strict=True
        ):
            values = pick(row)
            if channel.schema == POSE_IN_FRAME:
                out.append(_ENCODER.encode({"timestamp": stamp, "frame_id": "world", "pose": _pose(values, 0)}))
                continue
            if channel.schema == FRAME_TRANSFORMS:
                yaw = values[17]
                desired = list(values[14:17]) + [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
                out.append(
                    _ENCODER.encode(
                        {
                            "transforms": [
                                _transform(stamp, "trunk", values, 0),
                                _transform(stamp, "trunk_estimated", values, 7),
                                _transform(stamp, "trunk_desired", desired, 0),
                            ]
                        }
                    )
                )
                continue
            if strings_at:
                texts = list(values)
                for i in strings_at:
                    texts[i] = self.strings.get(int(texts[i]), "")
                values = tuple(texts)
            out.append(_ENCODER.encode(struct(*values)))
        return out


def _picker(index: list[int]) -> Callable[[Sequence[float]], tuple]:
    """The values of a row at `index`, as a tuple (one C call; `itemgetter` of one index gives no tuple)."""
    if len(index) == 1:
        at = index[0]
        return lambda row: (row[at],)
    return operator.itemgetter(*index)


def encode_event(data: dict) -> bytes:
    """An event message (a JSON object); numbers that are not finite become null."""
    return _ENCODER.encode(data if _all_finite(data) else _nulled(data))


def _all_finite(value: object) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, dict):
        return all(_all_finite(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return all(_all_finite(v) for v in value)
    return True


def _nulled(value: object) -> object:
    if isinstance(value, float):
        return _finite(value)
    if isinstance(value, dict):
        return {k: _nulled(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_nulled(v) for v in value]
    return value
