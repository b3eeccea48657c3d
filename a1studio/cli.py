"""`a1studio` command line: scenario, bench, reproduce, robustness, tune, serve, bridge, status, info, resim,
replay.

Every sub-command lives in its own module, which adds its parser through a
`register(subparsers)` function and sets `func` to the handler. Handlers
return the process exit code. Bad flag values exit with code 2 and one line
naming the flag.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
from typing import NoReturn

COMMAND_MODULES = (
    "a1studio.scenario_cli",
    "a1studio.bench",
    "a1studio.reproduce",
    "a1studio.robustness",
    "a1studio.tune.cli",
    "a1studio.ui.cli",
    "a1studio.link.cli",
    "a1studio.link.certs_cli",
    "a1studio.link.calibrate",
    "a1studio.link.hold",
    "a1studio.link.fake_a1",
    "a1studio.record.cli",
    "a1studio.soak",
)


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports errors as one line on stderr, exit code 2."""

    def error(self, message: str) -> NoReturn:
        """Print one line naming the problem and exit with code 2."""
        sys.stderr.write(f"a1studio: error: {message}\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    """The `a1studio` parser with every sub-command registered."""
    parser = OneLineParser(prog="a1studio", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # the reader went away (`a1studio info FILE | head`): stop quietly, as `cat` would
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # the interpreter's last flush would raise again
        return 128 + signal.SIGPIPE


if __name__ == "__main__":
    raise SystemExit(main())
