"""Early touchdown: a swing foot that meets the ground before its schedule says is standing.

On uneven ground (a ramp, a board, a bump) a swing foot can land before its
swing ends. Kept in swing, its joint PD drives it on along the planned path,
into the ground, and the growing contact force shoves the trunk back and
tilts it. A swing leg past `TOUCHDOWN_MIN_PROGRESS` of its swing whose force
sensor reads at least `TOUCHDOWN_FORCE_N` is therefore taken as in stance
from that tick until its scheduled stance begins (the estimator pins it,
the QP loads it, the joints hold it).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from a1studio.control.gait import GaitState
from a1studio.control.jit import njit

TOUCHDOWN_FORCE_N = 30.0  # well above a brushing foot, well below a loaded one (~40-60 N on three feet)
TOUCHDOWN_MIN_PROGRESS = 0.5  # a foot still lifting off can rub the ground: only the second half counts


class EarlyTouchdown:
    """Latches swing legs that land early (per leg) and reports them in stance."""

    def __init__(self) -> None:
        self.landed = np.zeros(4, bool)

    def reset(self) -> None:
        """No leg landed early."""
        self.landed[:] = False

    def apply(self, gait: GaitState, foot_force_n: np.ndarray) -> GaitState:
        """`gait` with the legs that landed early in stance; `foot_force_n` (4,) the force sensors [N]."""
        if not latch_landings(self.landed, gait.contact, gait.swing_progress, foot_force_n):
            return gait
        return replace(gait, contact=gait.contact | self.landed)


@njit
def latch_landings(
    landed: np.ndarray, contact: np.ndarray, swing_progress: np.ndarray, foot_force_n: np.ndarray
) -> bool:
    """Update the per-leg latch `landed` (4,) in place: a scheduled stance clears it, a swing leg past
    `TOUCHDOWN_MIN_PROGRESS` reading at least `TOUCHDOWN_FORCE_N` sets it. Returns whether any leg is latched."""
    for leg in range(4):
        swinging = not contact[leg]
        landed[leg] = swinging and (
            landed[leg] or (swing_progress[leg] >= TOUCHDOWN_MIN_PROGRESS and foot_force_n[leg] >= TOUCHDOWN_FORCE_N)
        )
    return bool(landed.any())
