"""Pushes: a force at a point of the trunk over a time window.

Forces are in the world frame [N]. A push may be modulated in time: with
`wave_hz > 0` its magnitude follows F (1 - cos(2 pi f (t - start))) / 2,
smoothly between 0 and F (the paper's time-varying vertical force). The point is a named site on the trunk
(center, front, back, left, right, top). MuJoCo's `xfrc_applied` acts at the
body's centre of mass, so a force at point p adds the torque (p - com) x F.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import mujoco
import numpy as np

PUSH_POINTS = ("center", "front", "back", "left", "right", "top")
PUSH_DIRECTIONS = {
    "front": (1.0, 0.0, 0.0),
    "back": (-1.0, 0.0, 0.0),
    "left": (0.0, 1.0, 0.0),
    "right": (0.0, -1.0, 0.0),
    "down": (0.0, 0.0, -1.0),
}
_PUSH_SPEC = re.compile(r"^\s*([^,@]+),([^,@]+),([^,@]+)@([^:]+):([^~]+)(?:~(.+))?$")


@dataclass(frozen=True)
class Push:
    force_n: tuple[float, float, float]
    start_s: float
    duration_s: float
    point: str = "center"
    wave_hz: float = 0.0

    def active(self, time_s: float) -> bool:
        return self.start_s <= time_s < self.start_s + self.duration_s

    def force_at(self, time_s: float) -> np.ndarray:
        """World-frame force [N] at `time_s` (zero outside the window)."""
        if not self.active(time_s):
            return np.zeros(3)
        scale = 1.0
        if self.wave_hz > 0:
            scale = 0.5 * (1.0 - np.cos(2.0 * np.pi * self.wave_hz * (time_s - self.start_s)))
        return scale * np.asarray(self.force_n)

    @classmethod
    def parse(cls, text: str) -> "Push":
        """Parse `FX,FY,FZ@T:DUR[~HZ]` (N, world frame; s, s; optional Hz)."""
        match = _PUSH_SPEC.match(text)
        if not match:
            raise ValueError(f"expected FX,FY,FZ@T:DUR[~HZ] (for example 0,60,0@2:0.1), got {text!r}")
        groups = [g for g in match.groups() if g is not None]
        try:
            numbers = [float(g) for g in groups]
        except ValueError:
            raise ValueError(f"expected numbers in FX,FY,FZ@T:DUR[~HZ], got {text!r}") from None
        fx, fy, fz, start, duration = numbers[:5]
        wave_hz = numbers[5] if len(numbers) > 5 else 0.0
        if not np.all(np.isfinite(numbers)) or start < 0 or duration <= 0 or wave_hz < 0:
            raise ValueError(f"need finite forces, T >= 0, DUR > 0 and HZ >= 0, got {text!r}")
        return cls((fx, fy, fz), start, duration, wave_hz=wave_hz)


def wrench_at_com(data: mujoco.MjData, body_id: int, site_id: int, force_n: np.ndarray) -> np.ndarray:
    """The [force, torque] to put in xfrc_applied for a force applied at a site."""
    lever = data.site_xpos[site_id] - data.xipos[body_id]
    return np.concatenate([force_n, np.cross(lever, force_n)])
