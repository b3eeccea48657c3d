"""Rows of a recording given as parts, and the string table (the side of a recorder that is not a control loop).

`parts_from` and `fill_row` build and copy one row from named fields, for
the bridge's recorder, where saying what is unknown (NaN) matters more than
speed; a control loop's tick is captured by `loop_capture.capture_tick`.
`StringTable` codes the few strings a row carries, for both.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from a1studio.record.channels import CAPTURE_FIELDS, ROW_WIDTH

CAPTURE_SIZES = tuple(len(columns) for _, columns in CAPTURE_FIELDS)  # columns per field


class StringTable:
    """Codes for the few strings a row carries (gait, QP status, source); `announce` tells the writer of a new
    one before the first row that uses it."""

    def __init__(self, announce: Callable[[int, str], None]):
        self._codes: dict[str, int] = {}
        self._announce = announce

    def code(self, text: str) -> int:
        """The code of `text` (a new code is announced first)."""
        code = self._codes.get(text)
        if code is None:
            code = self._codes[text] = len(self._codes)
            self._announce(code, text)
        return code


def parts_from(fields: dict[str, object]) -> list:
    """Row parts from {field: value} (`CAPTURE_FIELDS` names; a field left out is NaN): for a recorder that is not
    a control loop (the bridge), where speed matters less than saying what it does not know."""
    unknown = set(fields) - {name for name, _ in CAPTURE_FIELDS}
    if unknown:
        raise KeyError(f"recorder: unknown capture fields {sorted(unknown)}")
    return [
        fields.get(name, np.full(size, np.nan)) for (name, _), size in zip(CAPTURE_FIELDS, CAPTURE_SIZES, strict=True)
    ]


def fill_row(row: np.ndarray, parts: list) -> None:
    """Write `parts` into `row` (checked once against the schema's sizes on a mismatch)."""
    try:
        np.concatenate(parts, out=row)
    except ValueError:
        sizes = tuple(np.size(p) for p in parts)
        raise ValueError(
            f"recorder: row parts {sizes} do not match the schema {CAPTURE_SIZES} ({ROW_WIDTH} columns)"
        ) from None
