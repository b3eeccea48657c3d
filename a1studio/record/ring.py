"""A ring of tick rows in shared memory: the control loop writes, the writer process reads.

One producer (the loop thread) and one consumer (the writer process). The
header holds the rows written and the rows read; the producer writes row
`written % capacity` and then bumps `written`; the consumer reads up to
`written` and then bumps `read`. When the ring is full (the writer fell
`capacity` rows behind) `slot` returns None and the producer either waits
or drops the row (`drop` counts it): the ring itself never blocks.
Publication relies on stores becoming visible in program order (x86-64's
memory model; each row also carries its tick, which the consumer checks).
"""

from __future__ import annotations

from multiprocessing import shared_memory

import numpy as np

WRITTEN, READ, CLOSED, DROPPED = range(4)
_HEADER = 8  # int64 slots


class TickRing:
    """`capacity` rows of `width` float64 in one shared-memory block (see module docstring)."""

    def __init__(self, capacity: int, width: int, name: str | None = None):
        self.capacity, self.width = int(capacity), int(width)
        size = 8 * (_HEADER + self.capacity * self.width)
        self.owner = name is None
        self.shm = shared_memory.SharedMemory(name=name, create=self.owner, size=size if self.owner else 0)
        self.header = np.ndarray((_HEADER,), np.int64, self.shm.buf, 0)
        self.rows = np.ndarray((self.capacity, self.width), np.float64, self.shm.buf, 8 * _HEADER)
        # the producer's side, touched every tick: the header as a plain int64 memoryview (an item costs a tenth
        # of a numpy scalar) and the rows' views made once
        assert self.shm.buf is not None
        self._counts = self.shm.buf[: 8 * _HEADER].cast("q")
        self._slots = list(self.rows) if self.owner else []
        self._written = 0
        if self.owner:
            self.header[:] = 0
            self.rows.fill(0.0)  # touch every page now: a first write into a fresh page faults, on the loop thread

    @property
    def name(self) -> str:
        """The shared-memory block's name (for the consumer to attach)."""
        return self.shm.name

    # -- producer ---------------------------------------------------------------------
    def slot(self) -> np.ndarray | None:
        """The next row to fill, or None when the ring is full."""
        written = self._written
        if written - self._counts[READ] >= self.capacity:
            return None
        return self._slots[written % self.capacity]

    def drop(self) -> None:
        """Count a row the producer could not hand over (the ring was full)."""
        self._counts[DROPPED] += 1

    def publish(self) -> None:
        """The row from `slot` is filled: hand it to the consumer."""
        self._written += 1
        self._counts[WRITTEN] = self._written

    def close_for_writing(self) -> None:
        """No more rows will come."""
        self.header[CLOSED] = 1

    # -- consumer ---------------------------------------------------------------------
    def pending(self) -> tuple[int, int]:
        """(first unread row number, rows written)."""
        return int(self.header[READ]), int(self.header[WRITTEN])

    def row(self, number: int) -> list[float]:
        """A copy of row `number` (unread rows are never overwritten)."""
        return self.rows[number % self.capacity].tolist()

    def consumed(self, number: int) -> None:
        """Rows below `number` are read: the producer may reuse them."""
        self.header[READ] = number

    @property
    def closed(self) -> bool:
        """Whether the producer has finished."""
        return bool(self.header[CLOSED])

    @property
    def dropped(self) -> int:
        """Rows the producer dropped because the ring was full."""
        return int(self.header[DROPPED])

    def release(self) -> None:
        """Detach (and, for the owner, free the block)."""
        self._counts.release()
        del self.header, self.rows, self._slots
        self.shm.close()
        if self.owner:
            self.shm.unlink()
