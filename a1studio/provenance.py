"""Where a report came from: the commit of the code and the command that made it."""

from __future__ import annotations

import shlex
import subprocess
import sys
from pathlib import Path

REPO_DIR = Path(__file__).resolve().parent.parent


def commit_description() -> str:
    """`git describe`-like: the short commit, with "+ local changes" when the work tree differs from it."""
    try:
        commit = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=REPO_DIR, capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO_DIR,
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown (not a git checkout)"
    return commit + (" + local changes" if dirty else "")


def command_line(argv: list[str] | None = None) -> str:
    """The command as typed: `a1studio ARGS...`."""
    args = sys.argv[1:] if argv is None else argv
    return shlex.join(["a1studio", *args])
