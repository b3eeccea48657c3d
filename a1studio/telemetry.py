"""The telemetry ring: a preallocated numpy buffer of rows the control loop writes
and the UI (plots, recorder) reads at its own rate.

The schema (`TELEMETRY_FIELDS`) is written once: each field has a name and
its columns. The loop writes a row by field name (`Telemetry.write_fields`),
never by position; `TELEMETRY_COLUMNS` is the flat list of column names.

Fields: time [s]; the error state eta and the predictor's eta_hat
(position/orientation errors [m, rad] and rates); theta_hat and u2
[m/s^2, rad/s^2]; desired and actual height [m] and pitch [rad]; vertical
foot forces [N]; commanded and estimated forward speed [m/s]; the active
controller (1 adaptive) and the number of saturated joints.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike

AXES6 = ("x", "y", "z", "roll", "pitch", "yaw")


def _axes(prefix: str) -> tuple[str, ...]:
    return tuple(f"{prefix}_{a}" for a in AXES6)


TELEMETRY_FIELDS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("t", ("t",)),
    ("eta", _axes("eta") + _axes("eta_d")),
    ("eta_hat", _axes("eta_hat") + _axes("eta_hat_d")),
    ("theta_hat", _axes("theta_hat")),
    ("u2", _axes("u2")),
    ("height_des_m", ("height_des_m",)),
    ("height_m", ("height_m",)),
    ("pitch_des_rad", ("pitch_des_rad",)),
    ("pitch_rad", ("pitch_rad",)),
    ("fz_n", ("fz_FR_n", "fz_FL_n", "fz_RR_n", "fz_RL_n")),
    ("vx_cmd_mps", ("vx_cmd_mps",)),
    ("vx_mps", ("vx_mps",)),
    ("adaptive", ("adaptive",)),
    ("saturated_joints", ("saturated_joints",)),
)
TELEMETRY_COLUMNS: tuple[str, ...] = tuple(c for _, columns in TELEMETRY_FIELDS for c in columns)


def field_slices(fields: tuple[tuple[str, tuple[str, ...]], ...]) -> dict[str, slice]:
    """{field: its columns' slice of a row}."""
    slices, start = {}, 0
    for name, columns in fields:
        slices[name] = slice(start, start + len(columns))
        start += len(columns)
    return slices


class Telemetry:
    """A fixed-size ring of telemetry rows (one float per column of `fields`).

    The loop writes one row every few ticks; readers get a chronological copy.
    """

    def __init__(self, capacity_rows: int, fields: tuple[tuple[str, tuple[str, ...]], ...] = TELEMETRY_FIELDS):
        self.columns = tuple(c for _, columns in fields for c in columns)
        self.index = {name: i for i, name in enumerate(self.columns)}
        self.slices = field_slices(fields)
        self._rows = np.zeros((capacity_rows, len(self.columns)))
        self._scratch = np.zeros(len(self.columns))
        self._count = 0
        self._lock = threading.Lock()

    @property
    def capacity(self) -> int:
        """Rows kept."""
        return self._rows.shape[0]

    @property
    def count(self) -> int:
        """Rows written since the last clear."""
        return self._count

    def write_fields(self, values: Mapping[str, ArrayLike]) -> None:
        """Write one row from {field: value(s)}; every field of the schema must be given."""
        if values.keys() != self.slices.keys():
            missing, extra = self.slices.keys() - values.keys(), values.keys() - self.slices.keys()
            raise KeyError(f"telemetry row: missing {sorted(missing)}, unknown {sorted(extra)}")
        for name, value in values.items():
            self._scratch[self.slices[name]] = value
        self.write(self._scratch)

    def write(self, row: np.ndarray) -> None:
        """Write one whole row (in column order)."""
        with self._lock:
            self._rows[self._count % self.capacity] = row
            self._count += 1

    def clear(self) -> None:
        """Forget every row."""
        with self._lock:
            self._count = 0

    def latest(self, rows: int | None = None, every: int = 1) -> np.ndarray:
        """The newest `rows` rows (all kept rows by default), oldest first; with `every` > 1 only every
        `every`-th of them, ending on the newest (copied: a plot's window without copying what it skips)."""
        with self._lock:
            kept = min(self._count, self.capacity)
            n = kept if rows is None else min(rows, kept)
            end = self._count % self.capacity
            idx = (np.arange(end - n, end)[::-1][:: max(int(every), 1)][::-1]) % self.capacity
            return self._rows[idx]
