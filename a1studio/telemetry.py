"""The telemetry ring: a preallocated numpy buffer of rows the control loop writes
and the UI (plots, recorder) reads at its own rate.

Columns (`TELEMETRY_COLUMNS`): time [s]; the error state eta and the
predictor's eta_hat (position/orientation errors [m, rad] and rates); theta_hat
and u2 [m/s^2, rad/s^2]; desired and actual height [m] and pitch [rad];
vertical foot forces [N]; commanded and estimated forward speed [m/s]; the
active controller (1 adaptive) and the number of saturated joints.
"""

from __future__ import annotations

import threading

import numpy as np

AXES6 = ("x", "y", "z", "roll", "pitch", "yaw")
TELEMETRY_COLUMNS: tuple[str, ...] = (
    ("t",)
    + tuple(f"eta_{a}" for a in AXES6) + tuple(f"eta_d{a}" for a in AXES6)
    + tuple(f"eta_hat_{a}" for a in AXES6) + tuple(f"eta_hat_d{a}" for a in AXES6)
    + tuple(f"theta_hat_{a}" for a in AXES6)
    + tuple(f"u2_{a}" for a in AXES6)
    + ("height_des_m", "height_m", "pitch_des_rad", "pitch_rad")
    + ("fz_FR_n", "fz_FL_n", "fz_RR_n", "fz_RL_n")
    + ("vx_cmd_mps", "vx_mps", "adaptive", "saturated_joints")
)


class Telemetry:
    """A fixed-size ring of telemetry rows (one float per `TELEMETRY_COLUMNS` entry).

    The loop writes one row every few ticks; readers get a chronological copy.
    """

    def __init__(self, capacity_rows: int, columns: tuple[str, ...] = TELEMETRY_COLUMNS):
        self.columns = columns
        self.index = {name: i for i, name in enumerate(columns)}
        self._rows = np.zeros((capacity_rows, len(columns)))
        self._count = 0
        self._lock = threading.Lock()

    @property
    def capacity(self) -> int:
        return self._rows.shape[0]

    @property
    def count(self) -> int:
        """Rows written since the last clear."""
        return self._count

    def write(self, row: np.ndarray) -> None:
        with self._lock:
            self._rows[self._count % self.capacity] = row
            self._count += 1

    def clear(self) -> None:
        with self._lock:
            self._count = 0

    def latest(self, rows: int | None = None) -> np.ndarray:
        """The newest `rows` rows (all kept rows by default), oldest first."""
        with self._lock:
            kept = min(self._count, self.capacity)
            n = kept if rows is None else min(rows, kept)
            end = self._count % self.capacity
            idx = (np.arange(end - n, end)) % self.capacity
            return self._rows[idx].copy()
