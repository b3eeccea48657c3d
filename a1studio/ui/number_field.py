"""A number typed into the page, read strictly: what cannot be read is refused with a message.

Viser's number box (a Mantine NumberInput in the browser) drops characters it
does not expect before the server sees them (`5,5` arrives as 55, `1e9` as 19,
`12.5.3` as 12, `abc` as nothing), so a number the user types goes through a
text box instead and is parsed here: a plain decimal or scientific number
(`0.5`, `-3`, `.25`, `1e-3`), finite, inside the field's range, whole where a
count is asked. A text box reports every keystroke, so the text is read once it
has stood still for `SETTLE_S` (a partial `1e` while typing `1e-3` is not an
error); a refused text shows a message naming the text and the value kept, and
the box goes back to showing that value.
"""

from __future__ import annotations

import math
import re
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import viser

if TYPE_CHECKING:
    from a1studio.ui.widgets import Guard

NUMBER_RE = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")
SETTLE_S = 0.8  # a typed text is read once it has not changed for this long


class UnreadableNumber(ValueError):
    """A text that is not a number the field takes (the message says why)."""


def format_number(value: float, integer: bool = False) -> str:
    """How a field shows `value`: whole numbers without a decimal point, others in their shortest form."""
    return str(int(value)) if integer or float(value).is_integer() else repr(float(value))


def parse_number(text: str, lo: float, hi: float, integer: bool = False) -> float:
    """The number `text` says, checked against [`lo`, `hi`] (and whole if `integer`); UnreadableNumber if not."""
    stripped = text.strip()
    if not NUMBER_RE.fullmatch(stripped):
        raise UnreadableNumber(f"cannot read {text!r} as a number (use digits, one '.' and an optional e-exponent)")
    value = float(stripped)
    if not math.isfinite(value):
        raise UnreadableNumber(f"{text!r} is not a finite number")
    if not lo <= value <= hi:
        raise UnreadableNumber(f"{text!r} is outside {format_number(lo)} to {format_number(hi)}")
    if integer and not value.is_integer():
        raise UnreadableNumber(f"{text!r} is not a whole number")
    return value


@dataclass(frozen=True)
class NumberRange:
    """What a field accepts."""

    lo: float
    hi: float
    integer: bool = False


class NumberField:
    """A text box that holds one number. `value` is the last number read; `apply` is called with each new one.
    Call `settle` a few times a second (the page's status loop); it reads a text that has stood still."""

    def __init__(
        self,
        gui: viser.GuiApi,
        label: str,
        initial: float,
        accepts: NumberRange,
        refuse: Callable[[str], None],
        apply: Callable[[float], object] | None = None,
        hint: str | None = None,
        guard: Guard | None = None,
    ):
        self.label = label
        self.accepts = accepts
        self.value = float(initial)
        self._refuse = refuse
        self._apply = apply
        self._lock = threading.Lock()
        self._typed: tuple[str, float] | None = None  # (text, when it was typed, monotonic [s]) not yet read
        range_text = f"{format_number(accepts.lo)} to {format_number(accepts.hi)}"
        self.box = gui.add_text(
            label,
            initial_value=format_number(initial, accepts.integer),
            hint=f"{hint + ' ' if hint else ''}A number, {range_text}{', whole' if accepts.integer else ''}.",
        )
        # `guard`: the page's gate (a spectator's typing is refused and the box shows the kept value again)
        self.box.on_update(
            self._on_text
            if guard is None
            else guard(label, self._on_text, shown=lambda: format_number(self.value, self.accepts.integer))
        )

    def _on_text(self, event: viser.GuiEvent) -> None:
        if event.client is None:  # the server showing a value
            return
        with self._lock:
            self._typed = (str(event.target.value), time.monotonic())

    @property
    def pending(self) -> bool:
        """A typed text waits to be read."""
        with self._lock:
            return self._typed is not None

    def type_text(self, text: str, now_s: float | None = None) -> None:
        """Take `text` as typed into the box at `now_s` (what a browser's keystroke does)."""
        with self._lock:
            self._typed = (text, time.monotonic() if now_s is None else now_s)

    def settle(self, now_s: float | None = None) -> None:
        """Read a typed text that has stood still for `SETTLE_S`: apply its number, or refuse it with a message
        and show the value kept."""
        now = time.monotonic() if now_s is None else now_s
        with self._lock:
            if self._typed is None or now - self._typed[1] < SETTLE_S:
                return
            text, _ = self._typed
            self._typed = None
        try:
            value = parse_number(text, self.accepts.lo, self.accepts.hi, self.accepts.integer)
        except UnreadableNumber as err:
            self._refuse(f"{self.label}: {err}; kept {format_number(self.value, self.accepts.integer)}")
            self.show(self.value)
            return
        self.value = value
        self.show(value)
        if self._apply is not None:
            self._apply(value)

    def show(self, value: float) -> None:
        """Show `value` in the box (a value set elsewhere, or the one kept after a refusal)."""
        self.value = float(value)
        text = format_number(value, self.accepts.integer)
        if self.box.value != text:
            self.box.value = text  # type: ignore[misc]  # viser's value setter is not next to its getter
