"""A progress bar on stderr, one line redrawn in place (stdout stays free for results and JSON)."""

from __future__ import annotations

import sys

WIDTH = 30
LINE = 110  # characters: a shorter label clears what a longer one left


def show_progress(fraction: float, text: str) -> None:
    """Draw `[#####.....] text` for `fraction` in [0, 1]."""
    filled = int(WIDTH * min(max(fraction, 0.0), 1.0))
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (WIDTH - filled)}] {text}"[:LINE].ljust(LINE))
    sys.stderr.flush()
