"""The Recording block of the studio: a Record / Stop button, what is being recorded, the sessions list.

The studio records every session by default into the sessions folder
(`a1studio.record.sessions`); `Stop recording` finishes the file, `Record`
starts a new one (it still re-simulates from the session's start: it holds
every earlier input). The list shows the newest recordings with their size
and the commands that open them (`a1studio replay`, `resim`, `info`). The
folder is kept under its cap at every refresh (never the file being
written).
"""

from __future__ import annotations

import datetime
import threading
from dataclasses import dataclass, field
from pathlib import Path

import viser

from a1studio.record.recorder import RecordConfig
from a1studio.record.sessions import SessionsFolder
from a1studio.session import Session
from a1studio.ui.widgets import Guard

SHOWN_SESSIONS = 8


@dataclass(frozen=True)
class RecordingSettings:
    """How the studio records: the sessions folder, every how many ticks, on at start, extra header fields."""

    folder: SessionsFolder
    every_ticks: int = 1
    on_at_start: bool = True
    header: dict = field(default_factory=dict)

    def config(self) -> RecordConfig:
        """The configuration of the next session file."""
        return RecordConfig(
            self.folder.new_path(), every_ticks=self.every_ticks, max_file_bytes=self.folder.file_cap_bytes
        )


def start_session_recording(session: Session, settings: RecordingSettings) -> Path:
    """Start recording the session into a new file of the folder (RecordError if it cannot); returns its path."""
    settings.folder.path.mkdir(parents=True, exist_ok=True)
    config = settings.config()
    session.start_recording(config, **settings.header)
    assert config.path is not None
    return config.path


class RecordingBlock:
    """The block in the page (see module docstring)."""

    def __init__(self, gui: viser.GuiApi, session: Session, guard: Guard, settings: RecordingSettings):
        self.session, self.settings, self.guard = session, settings, guard
        self._busy = threading.Lock()
        self.status = gui.add_markdown(self._status_text())
        self.button = gui.add_button(
            self._button_label(),
            icon=viser.Icon.PLAYER_RECORD,
            color="red",
            hint="Start or finish recording this session to an MCAP file",
        )
        self.button.on_click(guard("record", lambda _e: self.toggle()))
        self.listing = gui.add_markdown(self._list_text())

    def toggle(self) -> None:
        """Stop the recording in progress, or start a new one (starting the writer process takes about a second)."""
        if not self._busy.acquire(blocking=False):
            return
        try:
            if self.session.recorder is not None:
                self.session.stop_recording()
            else:
                start_session_recording(self.session, self.settings)
        finally:
            self._busy.release()
        self.guard.on_page(self.update)

    def _button_label(self) -> str:
        return "Stop recording" if self.session.recorder is not None else "Record"

    def _status_text(self) -> str:
        recorder = self.session.recorder
        if recorder is None or recorder.path is None:
            return "_Not recording._"
        size = sum(p.stat().st_size for p in self._current_files())
        return f"● **Recording** to `{recorder.path.name}` ({size / 1e6:.1f} MB)"

    def _current_files(self) -> list[Path]:
        recorder = self.session.recorder
        if recorder is None or recorder.path is None:
            return []
        stem = recorder.path.stem
        return [f.path for f in self.settings.folder.files() if f.path.stem.startswith(stem)]

    def _list_text(self) -> str:
        files = self.settings.folder.files()[:SHOWN_SESSIONS]
        if not files:
            return f"_No recordings yet in_ `{self.settings.folder.path}`"
        lines = [
            f"Sessions in `{self.settings.folder.path}` (cap {self.settings.folder.cap_bytes / 1e6:.0f} MB):",
            "",
            "| file | size | saved |",
            "|---|---|---|",
        ]
        for f in files:
            saved = datetime.datetime.fromtimestamp(f.modified_s).strftime("%Y-%m-%d %H:%M:%S")
            lines.append(f"| `{f.path.name}` | {f.size_bytes / 1e6:.1f} MB | {saved} |")
        lines += ["", "Open one: `a1studio replay FILE` · `a1studio resim FILE` · `a1studio info FILE`"]
        return "\n".join(lines)

    def update(self) -> None:
        """Refresh the status and the list, and keep the folder under its cap."""
        self.settings.folder.enforce_cap(set(self._current_files()))
        self.button.label = self._button_label()
        self.status.content = self._status_text()
        self.listing.content = self._list_text()
