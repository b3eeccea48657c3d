"""What each gait is measured to hold: the largest speed and yaw-rate commands the page may give it.

Heading frame: vx forward, vy left [m/s], wz counter-clockwise [rad/s]. A
value is in the table when every run of

    a1studio scenario --gait G --vx V | --vy V | --wz V --payload 0|6 --controller baseline|adaptive --duration 6

in the realistic world with the default preset (iros2021) stays up with its
roll and pitch errors within `MAX_TILT_DEG` (a third of the fall tilt): the
largest such value of those tried (0.1, 0.15, 0.2, 0.25, 0.3, 0.36 m/s forward;
0.1 to 0.3 m/s back; 0.05 to 0.3 m/s sideways; 0.25 to 1 rad/s, both ways),
except the walk forward, held one step lower (0.3 m/s held within 16.6 deg in
these runs but fell when driven from the page in issue 11). One axis at a time:
the pad and the keys each drive one axis. Worst roll or pitch error at the
limit: walk 12.3 deg forward, 11.2 back, 10.4 sideways, 5.6 turning left, 9.7
turning right; trot 6.4 forward, 4.4 back, 10.0 sideways, 15.8 turning left,
1.7 turning right (0.1 rad/s, the baseline with 6 kg; the others held 0.5 rad/s
right within 2.4 deg). The next value tried fell or tilted beyond 20 deg: walk
0.2 m/s back 21.1 deg, 0.15 m/s sideways 25.8, 0.75 rad/s left 35.1, 0.5 rad/s
right fell; trot 1 rad/s left 26.6 deg, 0.25 rad/s right 28.3 deg (the
baseline trotting with 6 kg leans in right turns: 46.9 deg at 0.5 rad/s,
without falling). Both gaits turn right worse than left. Trot held every
speed tried. `stand` ignores speed
commands and a drive input while standing starts the walk, so it has the walk's
limits. Trot has its own attitude gains in the registry (`trot.*`, used in
place of `pd.*` while trotting), so choosing trot needs no preset: it holds in
place and at these speeds with the default one.
"""

from __future__ import annotations

from dataclasses import dataclass

MAX_TILT_DEG = 20.0
AXES = ("vx", "vy", "wz")


@dataclass(frozen=True)
class GaitLimits:
    """The command ranges one gait holds, (lowest, highest) each: forward speed vx and sideways speed vy (left
    positive) [m/s], yaw rate wz (counter-clockwise positive) [rad/s]; each range holds zero."""

    vx_mps: tuple[float, float]
    vy_mps: tuple[float, float]
    wz_radps: tuple[float, float]

    def range(self, axis: str) -> tuple[float, float]:
        """(lowest, highest) command of `axis` (`vx`, `vy` or `wz`)."""
        if axis == "vx":
            return self.vx_mps
        if axis == "vy":
            return self.vy_mps
        if axis == "wz":
            return self.wz_radps
        raise ValueError(f"unknown axis {axis!r} (expected one of {', '.join(AXES)})")

    def scaled(self, axis: str, fraction: float) -> float:
        """The command `fraction` (-1 to 1) of the way to the limit of `axis` on its side."""
        lo, hi = self.range(axis)
        return fraction * hi if fraction >= 0 else -fraction * lo

    def clamp(self, axis: str, value: float) -> float:
        """`value` brought inside the range of `axis`."""
        lo, hi = self.range(axis)
        return min(max(float(value), lo), hi)


GAIT_LIMITS: dict[str, GaitLimits] = {
    "walk": GaitLimits(vx_mps=(-0.15, 0.25), vy_mps=(-0.1, 0.1), wz_radps=(-0.25, 0.5)),
    "trot": GaitLimits(vx_mps=(-0.3, 0.36), vy_mps=(-0.3, 0.3), wz_radps=(-0.1, 0.75)),
}


def gait_limits(gait: str) -> GaitLimits:
    """The limits of `gait` (`stand` has the walk's: a drive input while standing starts the walk)."""
    return GAIT_LIMITS["walk" if gait == "stand" else gait]
