"""A recording as tables: one CSV (or Parquet) file per channel, and the `info` summary.

File names follow the topic (`/controller/l1` -> `controller.l1.csv`); the
first column is `log_time_s`, the others are the channel's fields (see
`reader.Recording.table`). Numbers are written with the shortest text that
reads back to the same double, so a CSV round-trips the recording exactly;
a missing number (NaN, JSON null) is an empty cell.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from a1studio.record.reader import Recording, Table


def table_name(topic: str) -> str:
    """The file stem of a topic's table."""
    return topic.strip("/").replace("/", ".") or "root"


def _cell(value: Any) -> Any:
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    if value is None:
        return ""
    return value


def _rows(table: Table) -> tuple[list[str], list[list[Any]]]:
    names = ["log_time_s", *table.columns]
    columns = [table.log_time_s, *table.columns.values()]
    return names, [
        [_cell(float(c[i]) if not isinstance(c, list) else c[i]) for c in columns] for i in range(len(table))
    ]


def export_csv(recording: Recording, directory: Path) -> list[Path]:
    """Write one CSV per channel with messages into `directory`; returns the files."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for topic in sorted(recording.messages):
        if not recording.messages[topic]:
            continue
        names, rows = _rows(recording.table(topic))
        path = directory / f"{table_name(topic)}.csv"
        with path.open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(names)
            writer.writerows(rows)
        written.append(path)
    return written


def export_parquet(recording: Recording, directory: Path) -> list[Path]:
    """Write one Parquet file per channel into `directory` (needs pyarrow; ImportError names the package)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise ImportError("--parquet needs pyarrow: pip install pyarrow (or a1studio[parquet])") from None
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for topic in sorted(recording.messages):
        if not recording.messages[topic]:
            continue
        table = recording.table(topic)
        arrays = {"log_time_s": table.log_time_s} | {
            name: ([None if v is None else str(v) for v in col] if isinstance(col, list) else col)
            for name, col in table.columns.items()
        }
        path = directory / f"{table_name(topic)}.parquet"
        pq.write_table(pa.table(arrays), path)
        written.append(path)
    return written


def info(recording: Recording) -> dict:
    """What `a1studio info --json` prints: duration, channels with counts, events, sizes, the run."""
    header = recording.header
    return {
        "file": str(recording.path),
        "duration_s": recording.duration_s,
        "channels": recording.counts(),
        "events": recording.events(),
        "inputs": len(recording.inputs()),
        "size_bytes": recording.size_bytes,
        "channel_bytes": {t: c.bytes for t, c in recording.channels.items()},
        "source": header.get("source"),
        "robot_kind": header.get("robot_kind"),
        "created": header.get("created"),
        "commit": header.get("commit"),
        "command": header.get("command"),
        "dt_s": header.get("dt_s"),
        "record_every": header.get("record_every"),
        "part": header.get("part", 1),
        "resimulable": resimulable(recording)[0],
        "result": recording.result,
    }


def resimulable(recording: Recording) -> tuple[bool, str]:
    """Whether `a1studio resim` can re-run this recording exactly, and why not."""
    header = recording.header
    if header.get("source") not in ("scenario", "session"):
        return False, f"a {header.get('source')} recording (only scenario and studio-session runs re-simulate)"
    if header.get("sim") is None or not header.get("embedded"):
        return False, "the robot was not simulated in the recording process (a robot over zenoh or a real A1)"
    return True, ""
