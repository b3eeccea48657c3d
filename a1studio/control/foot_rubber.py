"""The A1's rubber feet as a hardening spring-damper: how far a foot sinks under a load.

Units: m, N, N/m, N s/m, s. The rubber gives easily at first and stiffens as
it is squeezed toward the foot's core, the way MuJoCo's position-dependent
contact impedance does it (the simulated world uses exactly this law, see
a1studio/sim/world.py):

    F = g_k(s) k s + g_c(s) c ds/dt,
    g_k(s) = (d(s) / D0)^2 (1 - D0) / (1 - d(s)),   g_c(s) = (d(s) / D0) (1 - D0) / (1 - d(s)),

s the depth the foot sinks in, k and c the stiffness and damping of the
fresh rubber, d(s) MuJoCo's impedance sigmoid rising from D0 at s = 0 to
DMAX at s = w (the rubber's depth, `rubber_m`) with midpoint 1/2 and power
2, and constant beyond. (MuJoCo scales a direct solref's stiffness by
d / dmax^2 and the constraint's softness by (1 - d) / d: with solref
(-k w dmax^2 (1 - D0) / D0^2, -c w (1 - D0) / D0), w the foot body's inverse
weight, a foot at rest sinks exactly as g_k says, checked against MuJoCo in
tests/test_world.py. Moving, a MuJoCo soft contact is no pure spring-damper,
its force also carries what the rest of the body pushes with ("virtual mass"):
the damping term is the closest such law, within about 1 mm of MuJoCo over a
hard landing.) g_k grows from 1 to 36 at the
rubber's depth: it bottoms out. With the realistic world's k = 900 N/m and
w = 2.4 cm a standing A1 (about 30 N a foot) sinks 1.0 cm, a loaded trot
(90 N) 1.35 cm, a hard landing (180 N) 1.6 cm. A foot with k = 0 is rigid.
"""

from __future__ import annotations

import math

from a1studio.control.jit import njit

D0 = 0.3  # MuJoCo solimp dmin: the impedance of the fresh rubber
DMAX = 0.8  # solimp dmax: the impedance of the rubber squeezed to its depth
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
def stiffening(sink_m: float, rubber_m: float) -> float:
    """g_k(s) = (d / D0)^2 (1 - D0) / (1 - d): how much stiffer than fresh the rubber is at `sink_m`."""
    d = impedance(sink_m, rubber_m)
    return (d / D0) ** 2 * (1.0 - D0) / (1.0 - d)


@njit
def damping_growth(sink_m: float, rubber_m: float) -> float:
    """g_c(s) = (d / D0) (1 - D0) / (1 - d): how much more damped than fresh the rubber is at `sink_m`."""
    d = impedance(sink_m, rubber_m)
    return (d / D0) * (1.0 - D0) / (1.0 - d)


@njit
def force_at_rest_n(sink_m: float, stiffness_n_per_m: float, rubber_m: float) -> float:
    """The static load [N] that makes a foot sink `sink_m`: g_k(s) k s."""
    return stiffening(sink_m, rubber_m) * stiffness_n_per_m * sink_m


@njit
def sink_at_rest_m(force_n: float, stiffness_n_per_m: float, rubber_m: float) -> float:
    """The depth [m] a static load sinks a foot (the inverse of `force_at_rest_n`; 0 for rigid feet)."""
    if stiffness_n_per_m <= 0.0 or force_n <= 0.0:
        return 0.0
    lo, hi = 0.0, force_n / stiffness_n_per_m  # g_k >= 1, so the sink is at most F / k
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if force_at_rest_n(mid, stiffness_n_per_m, rubber_m) < force_n:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@njit
def sink_step_m(
    sink_m: float, force_n: float, stiffness_n_per_m: float, damping_nspm: float, rubber_m: float, dt_s: float
) -> float:
    """The sink one tick on under a force `force_n` held over the tick: ds/dt = (F - g_k k s) / (g_c c),
    taken as the exact first-order step with g_k, g_c frozen at the start of the tick (rigid: 0; no
    damping: the static sink)."""
    if stiffness_n_per_m <= 0.0:
        return 0.0
    if damping_nspm <= 0.0:
        return sink_at_rest_m(force_n, stiffness_n_per_m, rubber_m)
    spring = stiffening(sink_m, rubber_m) * stiffness_n_per_m
    damper = damping_growth(sink_m, rubber_m) * damping_nspm
    target = max(force_n, 0.0) / spring
    return target + (sink_m - target) * math.exp(-dt_s * spring / damper)


def solref_for(stiffness_n_per_m: float, damping_nspm: float, inverse_weight: float) -> tuple[float, float]:
    """MuJoCo's direct solref (-S, -B) that makes a foot of body inverse weight `inverse_weight` this rubber."""
    return (
        -stiffness_n_per_m * inverse_weight * DMAX**2 * (1.0 - D0) / D0**2,
        -damping_nspm * inverse_weight * (1.0 - D0) / D0,
    )
