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
        swinging = ~gait.contact
        self.landed &= swinging  # a scheduled stance clears the latch
        self.landed |= swinging & (gait.swing_progress >= TOUCHDOWN_MIN_PROGRESS) & (foot_force_n >= TOUCHDOWN_FORCE_N)
        if not self.landed.any():
            return gait
        return replace(gait, contact=gait.contact | self.landed)
