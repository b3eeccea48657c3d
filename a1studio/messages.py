"""The last few messages for the page (info, warnings, errors), thread-safe, also sent to the log."""

from __future__ import annotations

import collections
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

log = logging.getLogger("a1studio.session")
LEVELS = ("info", "warning", "error")


@dataclass(frozen=True)
class Message:
    """One message: wall-clock time [s since the epoch], level (one of `LEVELS`) and text."""

    wall_time_s: float
    level: str
    text: str


class MessageLog:
    """A bounded log of messages; `count` grows with every message (for readers that poll)."""

    def __init__(self, keep: int = 30):
        self._messages: collections.deque[Message] = collections.deque(maxlen=keep)
        self._lock = threading.Lock()
        self.count = 0
        self.listener: Callable[[Message], None] | None = None  # told of every message (the recorder)

    def add(self, level: str, text: str) -> None:
        """Record a message (an unknown level counts as an error) and log it."""
        level = level if level in LEVELS else "error"
        {"info": log.info, "warning": log.warning, "error": log.error}[level]("%s", text)
        message = Message(time.time(), level, text)
        with self._lock:
            self._messages.append(message)
            self.count += 1
        if self.listener is not None:
            self.listener(message)

    def latest(self, n: int = 5) -> list[Message]:
        """The newest `n` messages, oldest first."""
        with self._lock:
            return list(self._messages)[-n:]
