"""`a1studio info`, `export`, `resim` and `replay`: recordings from the command line.

    a1studio info FILE [--json]
    a1studio export FILE --csv DIR | --parquet DIR
    a1studio resim FILE [--set KEY=VALUE ...] [--controller baseline|adaptive] [--out FILE] [--json]
    a1studio replay FILE [--compare FILE] [--port PORT]

A file that cannot be read (missing, truncated, corrupt) is one line naming
the file and the byte offset, exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from a1studio.params import ParamError
from a1studio.record.export import export_csv, export_parquet, info
from a1studio.record.reader import RecordingError, read_recording
from a1studio.record.recorder import RecordError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `info`, `export`, `resim` and `replay` to the command line."""
    from a1studio.scenario_cli import override
    from a1studio.scenarios import CONTROLLERS
    from a1studio.ui.cli import port_number

    p = subparsers.add_parser("info", help="what a recording holds: channels, duration, sizes, events")
    p.add_argument("file", type=Path)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run_info)

    e = subparsers.add_parser("export", help="a recording as one table per channel (CSV or Parquet)")
    e.add_argument("file", type=Path)
    target = e.add_mutually_exclusive_group(required=True)
    target.add_argument("--csv", type=Path, metavar="DIR", help="write DIR/<channel>.csv")
    target.add_argument("--parquet", type=Path, metavar="DIR", help="write DIR/<channel>.parquet (needs pyarrow)")
    e.set_defaults(func=run_export)

    r = subparsers.add_parser("resim", help="re-run a recorded simulation exactly, or with changed parameters")
    r.add_argument("file", type=Path)
    r.add_argument(
        "--set",
        type=override,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="change a parameter from the start, e.g. pd.kp_z=60 (repeatable)",
    )
    r.add_argument("--controller", choices=CONTROLLERS, default=None, help="start with this controller")
    r.add_argument(
        "--out",
        type=Path,
        default=None,
        help="the re-run's recording (default NAME.resim.mcap, NAME.resim-changed.mcap when changed)",
    )
    r.add_argument("--json", action="store_true", help="print only the JSON object")
    r.set_defaults(func=run_resim)

    v = subparsers.add_parser("replay", help="open a recording in the studio: timeline, pose, overlays, plots")
    v.add_argument("file", type=Path)
    v.add_argument("--compare", type=Path, default=None, metavar="FILE", help="a second recording overlaid (A/B)")
    v.add_argument("--host", default="127.0.0.1")
    v.add_argument("--port", type=port_number, default=8080, help="port; a taken port moves on to the next")
    v.set_defaults(func=run_replay)


def add_record_flags(parser: argparse.ArgumentParser) -> None:
    """--record FILE and --record-every N (scenario, bridge)."""
    from a1studio.sim.options import whole_number_from

    parser.add_argument(
        "--record",
        type=Path,
        default=None,
        metavar="FILE",
        help="record the run to an MCAP file (a1studio info / replay / resim / export read it)",
    )
    parser.add_argument(
        "--record-every",
        type=whole_number_from(1),
        default=1,
        metavar="N",
        help="with --record: record every N-th tick (default 1: the full control rate)",
    )


def _fail(command: str, err: Exception) -> int:
    sys.stderr.write(f"a1studio {command}: {err}\n")
    return 2


def run_info(args: argparse.Namespace) -> int:
    """Print what a recording holds."""
    try:
        summary = info(read_recording(args.file, topics=_event_topics()))
    except RecordingError as err:
        return _fail("info", err)
    if args.json:
        print(json.dumps(summary))
        return 0
    print(
        f"{summary['file']}: {summary['source']} recording, {summary['duration_s']:.3f} s, "
        f"{summary['size_bytes'] / 1e6:.2f} MB, every {summary['record_every']} tick(s) of "
        f"{1e3 * (summary['dt_s'] or 0):g} ms, {'re-simulable' if summary['resimulable'] else 'not re-simulable'}"
    )
    print(f"  created {summary['created']} by `{summary['command']}` (commit {summary['commit']})")
    for topic, count in sorted(summary["channels"].items()):
        print(f"  {topic:26s} {count:9d} messages {summary['channel_bytes'][topic] / 1e6:9.2f} MB")
    for event in summary["events"]:
        fields = ", ".join(f"{k}={v}" for k, v in event.items() if k not in ("t_s", "channel", "tick"))
        print(f"  {event['t_s']:9.3f} s  {event['channel']:22s} {fields}")
    return 0


def _event_topics() -> tuple[str, ...]:
    from a1studio.record.reader import EVENT_TOPICS

    return EVENT_TOPICS + ("/inputs",)


def run_export(args: argparse.Namespace) -> int:
    """Write one table per channel."""
    try:
        recording = read_recording(args.file, topics=None)
        written = export_csv(recording, args.csv) if args.csv else export_parquet(recording, args.parquet)
    except (RecordingError, ImportError, OSError) as err:
        return _fail("export", err)
    print(json.dumps({"files": [str(p) for p in written]}))
    return 0


def run_resim(args: argparse.Namespace) -> int:
    """Re-run a recording and print the JSON comparison."""
    from a1studio.record.resim import ResimRequest, default_out, resim

    overrides = dict(args.set)
    out = args.out or default_out(args.file, bool(overrides) or args.controller is not None)
    try:
        result = resim(args.file, ResimRequest(out, overrides, args.controller))
    except (RecordingError, RecordError, ParamError, ValueError, OSError) as err:
        return _fail("resim", err)
    print(json.dumps(result))
    if not args.json:
        sys.stderr.write(
            f"a1studio resim: largest trunk deviation {result['max_deviation_m']:.3g} m over "
            f"{result['ticks_compared']} ticks; the re-run is in {result['out']}\n"
        )
    return 0


def run_replay(args: argparse.Namespace) -> int:
    """Serve the replay page until Ctrl-C."""
    from a1studio.ui.replay import serve_replay

    try:
        return serve_replay(args.file, args.compare, args.host, args.port)
    except (RecordingError, ValueError, OSError) as err:
        return _fail("replay", err)
