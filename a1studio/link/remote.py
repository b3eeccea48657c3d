"""The A1's wireless remote: its 40 raw bytes in every state datagram (the SDK's `xRockerBtnDataStruct`).

Layout (little-endian): head u8 x2 at 0; buttons u16 at 2 (bit 0 = the least
significant bit of byte 2); sticks and the L2 trigger as f32: lx at 4, rx at
8, ry at 12, L2 at 16, ly at 20; 16 unused bytes at 24. Buttons from bit 0:
R1, L1, start, select, R2, L2, F1, F2, A, B, X, Y, up, right, down, left.
Stick axes are dimensionless in [-1, 1]: lx / rx positive to the right, ly /
ry positive forward (up). This layout is the vendor header's; it was not
checked against a real remote.

`drive_axes` maps the sticks to a normalised velocity command: left stick
forward / sideways, right stick turn, with a dead zone.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

REMOTE_BYTES = 40
BUTTONS = ("R1", "L1", "start", "select", "R2", "L2", "F1", "F2", "A", "B", "X", "Y", "up", "right", "down", "left")
_LAYOUT = struct.Struct("<2BH5f16x")  # head, buttons, lx, rx, ry, L2, ly
assert _LAYOUT.size == REMOTE_BYTES
DEFAULT_ESTOP_COMBO = ("L2", "B")


@dataclass(frozen=True)
class RemoteState:
    """Buttons held (names from `BUTTONS`) and the stick axes in [-1, 1] (the L2 trigger in [0, 1])."""

    buttons: frozenset[str] = frozenset()
    lx: float = 0.0
    ly: float = 0.0
    rx: float = 0.0
    ry: float = 0.0
    l2: float = 0.0

    def holds(self, combo: tuple[str, ...]) -> bool:
        """All buttons of `combo` are held (an empty combo is never held)."""
        return bool(combo) and set(combo) <= self.buttons


def _axis(value: float, lo: float = -1.0) -> float:
    """A stick reading clipped to [lo, 1]; NaN or garbage reads as 0 (centred)."""
    return min(max(value, lo), 1.0) if math.isfinite(value) else 0.0


def buttons_mask(names) -> int:
    """The u16 of the buttons held (bit i = `BUTTONS[i]`)."""
    return sum(1 << BUTTONS.index(name) for name in names)


def decode_remote(raw) -> RemoteState:
    """The remote's state from its 40 bytes (a list of ints or bytes); raises ValueError otherwise."""
    data = bytes(raw)
    if len(data) != REMOTE_BYTES:
        raise ValueError(f"wireless remote: {len(data)} bytes, expected {REMOTE_BYTES}")
    _, _, mask, lx, rx, ry, l2, ly = _LAYOUT.unpack(data)
    held = frozenset(name for bit, name in enumerate(BUTTONS) if mask >> bit & 1)
    return RemoteState(held, _axis(lx), _axis(ly), _axis(rx), _axis(ry), _axis(l2, 0.0))


def encode_remote(state: RemoteState, head: tuple[int, int] = (0, 0)) -> bytes:
    """40 bytes carrying `state` (what a remote would send; used by `fake-a1`)."""
    return _LAYOUT.pack(*head, buttons_mask(state.buttons), state.lx, state.rx, state.ry, state.l2, state.ly)


def parse_combo(text: str) -> tuple[str, ...]:
    """ "L2+B" -> ("L2", "B"); "none" -> () (no remote e-stop). Raises ValueError naming the bad button."""
    if text.strip().lower() == "none":
        return ()
    names = tuple(part.strip() for part in text.split("+"))
    for name in names:
        if name not in BUTTONS:
            raise ValueError(f"--remote-estop: unknown button {name!r} (buttons: {', '.join(BUTTONS)}; or none)")
    return names


STICK_DEAD_ZONE = 0.08  # deflections below this read as zero


def _shaped(axis: float, dead_zone: float) -> float:
    """Dead zone, then a linear ramp from 0 at its edge to 1 at full deflection."""
    if abs(axis) <= dead_zone:
        return 0.0
    return math.copysign((abs(axis) - dead_zone) / (1.0 - dead_zone), axis)


def drive_axes(state: RemoteState, dead_zone: float = STICK_DEAD_ZONE) -> tuple[float, float, float]:
    """(forward, left, turn counter-clockwise), each in [-1, 1], from the sticks: left stick
    up = forward, left stick right = to the right, right stick right = turn right."""
    return _shaped(state.ly, dead_zone), -_shaped(state.lx, dead_zone), -_shaped(state.rx, dead_zone)
