"""`--model PATH`: the A1 description a command simulates and its controller drives.

Shared by every command that builds a simulated A1 or a controller for one
(scenario, serve, reproduce, bridge --sim). The file is loaded by
a1studio.sim.model_loader; here it is only checked to exist, so a typo fails
at once with the flag's name.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def model_file(text: str) -> str:
    """argparse type: an existing file's path (its content is checked when it is loaded)."""
    if not Path(text).is_file():
        raise argparse.ArgumentTypeError(f"no such file: {text!r}")
    return text


def add_model_flag(parser: argparse.ArgumentParser, help_suffix: str = "") -> None:
    """Add `--model PATH` (the A1 description simulated and driven) to a sub-command."""
    parser.add_argument("--model", type=model_file, default=None, metavar="PATH",
                        help="an A1 MJCF in the conventions of the public MuJoCo A1 descriptions "
                             f"(default: models/a1.xml){help_suffix}")
