"""Where a generated report came from: the commit of the code and the command that ran it."""

from __future__ import annotations

import shlex
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent


def source_commit() -> str:
    """The git commit of the running code (with "-dirty" for uncommitted changes), or the
    installed package's version when it does not run from a checkout."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=_PACKAGE_DIR, capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=_PACKAGE_DIR,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        try:
            return f"a1studio {version('a1studio')} (not a git checkout)"
        except PackageNotFoundError:
            return "unknown"
    return head + ("-dirty" if dirty else "")


def command_line(argv: list[str] | None = None) -> str:
    """The `a1studio ...` command as the user typed it (this process's arguments by default)."""
    args = sys.argv[1:] if argv is None else argv
    return shlex.join(["a1studio", *args])


def provenance_line(command: str) -> str:
    """One markdown sentence naming the commit and the command."""
    return f"Generated from commit `{source_commit()}` by `{command}`."
