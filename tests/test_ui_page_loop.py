"""Page changes from the studio's own threads run on viser's event loop (a1studio/ui/page_loop.py)."""

from __future__ import annotations

import collections
import logging
import sys
import threading
import time

import pytest
from studio_fixture import running_studio, wait_until

from a1studio.ui.headless import HeadlessClient

CHURN_S = 20.0  # how long browsers come and go while the streamer runs
BROWSERS = 6  # connected at once


class ErrorCount(logging.Handler):
    """Counts log records at ERROR and above (the streamer's, the callbacks' Guard's, asyncio's own)."""

    def __init__(self) -> None:
        super().__init__(logging.ERROR)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


@pytest.fixture
def fine_thread_switching():
    """Switch threads every microsecond, so that unsafe interleavings of threads show within seconds."""
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        yield
    finally:
        sys.setswitchinterval(interval)


def test_browsers_coming_and_going_while_the_streamer_runs_raise_nothing(fine_thread_switching, capfd):
    """The streamer updates the scene, plots, status and widgets while browsers connect and leave: an asyncio
    event of viser's set from the streamer thread (not viser's loop) made `deque mutated during iteration`."""
    errors = ErrorCount()
    root = logging.getLogger()
    root.addHandler(errors)
    thread_errors: list[threading.ExceptHookArgs] = []
    hook = threading.excepthook
    threading.excepthook = thread_errors.append
    try:
        with running_studio() as studio:
            session = studio.session
            clients = collections.deque(HeadlessClient(studio.url) for _ in range(BROWSERS))
            end, visits = time.monotonic() + CHURN_S, 0
            while time.monotonic() < end:  # the oldest browser leaves, a new one comes
                clients.popleft().close()
                clients.append(HeadlessClient(studio.url))
                visits += 1
                time.sleep(0.02)
            while clients:
                clients.popleft().close()
            wait_until(lambda: session.clients == 0, what="every browser to leave")
            tick = session.tick
            wait_until(lambda: session.tick > tick + 50, what="the session to keep running")
            page_errors = [m.text for m in session.messages.latest() if m.level == "error"]
    finally:
        threading.excepthook = hook
        root.removeHandler(errors)
    viser_errors = capfd.readouterr().err.count("Task failed with exception")
    assert visits > 20
    assert [r.getMessage() for r in errors.records] == []
    assert page_errors == []
    assert thread_errors == []
    assert viser_errors == 0
