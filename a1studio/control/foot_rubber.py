"""The A1's rubber feet as a hardening spring-damper: how far a foot sinks under a load.

Units: m, N, N/m, N s/m, s. The rubber gives easily at first and stiffens as
it is squeezed toward the foot's core, the way MuJoCo's position-dependent
contact impedance does it (the simulated world uses exactly this law, see
a1studio/sim/world.py):

    F = g(s) (k s + c ds/dt),   g(s) = (1 - D0) / (1 - d(s)),

s the depth the foot sinks in, k and c the stiffness and damping of the
fresh rubber, d(s) MuJoCo's impedance sigmoid rising from D0 at s = 0 to
DMAX at s = w (the rubber's depth, `rubber_m`) with midpoint 1/2 and power
2, and constant beyond. g grows from 1 to (1 - D0) / (1 - DMAX) = 23: the
rubber bottoms out. With the realistic world's k = 1500 N/m and w = 2 cm a
standing A1 (about 30 N a foot) sinks 1.0 cm, a trotting one (60-90 N) 1.3-1.4 cm.
A foot with k = 0 is rigid (s = 0).
"""

from __future__ import annotations

import math

from a1studio.control.jit import njit

D0 = 0.3  # MuJoCo solimp dmin: the impedance of the fresh rubber
DMAX = 0.97  # solimp dmax: the impedance of the rubber squeezed to its depth
MIDPOINT, POWER = 0.5, 2.0  # solimp midpoint and power of the sigmoid


@njit
def impedance(sink_m: float, rubber_m: float) -> float:
    """MuJoCo's contact impedance d at a penetration `sink_m` for solimp (D0, DMAX, rubber_m, 0.5, 2)."""
    if rubber_m <= 0.0:
        return DMAX
    x = min(max(sink_m / rubber_m, 0.0), 1.0)
    if x <= MIDPOINT:
        y = x**POWER / MIDPOINT ** (POWER - 1.0)
    else:
        y = 1.0 - (1.0 - x) ** POWER / (1.0 - MIDPOINT) ** (POWER - 1.0)
    return D0 + y * (DMAX - D0)


@njit
def hardening(sink_m: float, rubber_m: float) -> float:
    """g(s) = (1 - D0) / (1 - d(s)): how much stiffer than fresh the rubber is at `sink_m`."""
    return (1.0 - D0) / (1.0 - impedance(sink_m, rubber_m))


@njit
def force_at_rest_n(sink_m: float, stiffness_n_per_m: float, rubber_m: float) -> float:
    """The static load [N] that makes a foot sink `sink_m`: g(s) k s."""
    return hardening(sink_m, rubber_m) * stiffness_n_per_m * sink_m


@njit
def sink_at_rest_m(force_n: float, stiffness_n_per_m: float, rubber_m: float) -> float:
    """The depth [m] a static load sinks a foot (the inverse of `force_at_rest_n`; 0 for rigid feet)."""
    if stiffness_n_per_m <= 0.0 or force_n <= 0.0:
        return 0.0
    lo, hi = 0.0, force_n / stiffness_n_per_m  # g >= 1, so the sink is at most F / k
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if force_at_rest_n(mid, stiffness_n_per_m, rubber_m) < force_n:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@njit
def sink_step_m(sink_m: float, force_n: float, stiffness_n_per_m: float, damping_nspm: float, rubber_m: float,
                dt_s: float) -> float:
    """The sink one tick on under a force `force_n` held over the tick: ds/dt = (F / g(s) - k s) / c,
    taken as the exact first-order step toward the sink F / (g k) at the start of the tick (rigid: 0;
    no damping: the static sink)."""
    if stiffness_n_per_m <= 0.0:
        return 0.0
    if damping_nspm <= 0.0:
        return sink_at_rest_m(force_n, stiffness_n_per_m, rubber_m)
    g = hardening(sink_m, rubber_m)
    target = max(force_n, 0.0) / (g * stiffness_n_per_m)
    return target + (sink_m - target) * math.exp(-dt_s * stiffness_n_per_m / damping_nspm)
