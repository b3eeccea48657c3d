"""The sessions folder: where the studio records every session by default, kept under a size cap.

The folder is the platform's user-data place (`A1STUDIO_SESSIONS_DIR`
overrides it): `%LOCALAPPDATA%\\a1studio\\sessions` on Windows,
`~/Library/Application Support/a1studio/sessions` on macOS,
`$XDG_DATA_HOME/a1studio/sessions` (default `~/.local/share/...`)
elsewhere. Each session is `session-YYYYMMDD-HHMMSS.mcap`; a file that
reaches `file_cap_bytes` goes on in `....part2.mcap` and so on (rotation,
each part re-simulable: it holds the session's inputs from the start).
`enforce_cap` deletes the oldest recordings until the folder is under
`cap_bytes`, never one being written.
"""

from __future__ import annotations

import datetime
from dataclasses import dataclass
from pathlib import Path

from a1studio.resources import user_data_dir

MIB = 1024 * 1024


def default_sessions_dir() -> Path:
    """The sessions folder of this platform (see module docstring)."""
    return user_data_dir("sessions", "A1STUDIO_SESSIONS_DIR")


@dataclass(frozen=True)
class SessionFile:
    """One recording in the folder: path, size [bytes], last change [s since the epoch]."""

    path: Path
    size_bytes: int
    modified_s: float


@dataclass(frozen=True)
class SessionsFolder:
    """The folder, its cap and the size at which a recording rotates into its next part [bytes]."""

    path: Path
    cap_bytes: int = 2048 * MIB
    file_cap_bytes: int = 256 * MIB

    def validate(self) -> None:
        """Raise ValueError naming the flag of a bad setting."""
        if self.cap_bytes < MIB:
            raise ValueError(f"--sessions-cap-mb: expected at least 1 MB, got {self.cap_bytes / MIB:g}")
        if not MIB <= self.file_cap_bytes <= self.cap_bytes:
            raise ValueError("--sessions-file-mb: expected at least 1 MB and at most the folder's cap")

    def new_path(self, now: datetime.datetime | None = None) -> Path:
        """A new session's file name (never an existing one)."""
        stamp = (now or datetime.datetime.now()).strftime("%Y%m%d-%H%M%S")
        path = self.path / f"session-{stamp}.mcap"
        n = 2
        while path.exists():
            path = self.path / f"session-{stamp}-{n}.mcap"
            n += 1
        return path

    def files(self) -> list[SessionFile]:
        """The recordings in the folder, newest first."""
        if not self.path.is_dir():
            return []
        found = []
        for p in self.path.glob("*.mcap"):
            try:
                stat = p.stat()
            except OSError:
                continue
            found.append(SessionFile(p, stat.st_size, stat.st_mtime))
        return sorted(found, key=lambda f: (f.modified_s, f.path.name), reverse=True)

    def total_bytes(self) -> int:
        """What the recordings take together."""
        return sum(f.size_bytes for f in self.files())

    def enforce_cap(self, writing: set[Path] | None = None) -> list[Path]:
        """Delete the oldest recordings until the folder is under its cap (never those in `writing`); returns
        what was deleted."""
        writing = {p.resolve() for p in (writing or set())}
        files = self.files()
        total = sum(f.size_bytes for f in files)
        removed = []
        for f in reversed(files):  # oldest first
            if total <= self.cap_bytes:
                break
            if f.path.resolve() in writing:
                continue
            try:
                f.path.unlink()
            except OSError:
                continue
            total -= f.size_bytes
            removed.append(f.path)
        return removed
