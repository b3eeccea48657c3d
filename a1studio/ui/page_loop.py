"""Page changes from the studio's own threads, run on viser's event loop.

Viser is not thread-safe in one place that matters: queuing a message (any
widget, markdown, scene node or camera change) sets an `asyncio.Event` of
its message buffer from the calling thread, and `asyncio.Event.set` walks
the deque of the loop's waiters while viser's loop thread may be adding or
removing a waiter (a browser connecting or leaving): `RuntimeError: deque
mutated during iteration`, now and then. So every page change made outside
viser's loop (the streamer thread, callbacks in viser's thread pool) goes
through `PageLoop.run`, which hands it to the loop with
`loop.call_soon_threadsafe` and waits for it (`ViserServer.get_event_loop`
is viser's own hook for this).
"""

from __future__ import annotations

import asyncio
import concurrent.futures
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


class PageLoop:
    """Runs callables on one asyncio event loop (viser's) and waits for them."""

    def __init__(self, loop: asyncio.AbstractEventLoop, timeout_s: float = 5.0):
        """`timeout_s`: the longest `run` waits for the loop [s] (TimeoutError after, and the call is dropped)."""
        self.loop = loop
        self.timeout_s = timeout_s

    def on_loop(self) -> bool:
        """Whether the caller runs on the loop (then `run` calls at once)."""
        try:
            return asyncio.get_running_loop() is self.loop
        except RuntimeError:
            return False

    def run(self, func: Callable[[], T]) -> T:
        """Run `func()` on the loop and return its result (or raise what it raised). On the loop itself: at once."""
        if self.on_loop():
            return func()
        future: concurrent.futures.Future[T] = concurrent.futures.Future()

        def call() -> None:
            if not future.set_running_or_notify_cancel():
                return  # the caller gave up waiting
            try:
                future.set_result(func())
            except BaseException as err:  # handed to the caller
                future.set_exception(err)

        self.loop.call_soon_threadsafe(call)
        try:
            return future.result(self.timeout_s)
        except concurrent.futures.TimeoutError:
            future.cancel()
            raise
