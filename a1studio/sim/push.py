"""Pushes on the MuJoCo trunk (the value type is `sim_extras.Push`): a force at a point over a time window.

Forces are in the world frame [N]. A push may be modulated in time: with
`wave_hz > 0` its magnitude follows F (1 - cos(2 pi f (t - start))) / 2,
smoothly between 0 and F (the paper's time-varying vertical force). The point is a named site on the trunk
(center, front, back, left, right, top). MuJoCo's `xfrc_applied` acts at the
body's centre of mass, so a force at point p adds the torque (p - com) x F.
"""

from __future__ import annotations

import mujoco
import numpy as np


def wrench_at_com(data: mujoco.MjData, body_id: int, site_id: int, force_n: np.ndarray) -> np.ndarray:
    """The [force, torque] to put in xfrc_applied for a force applied at a site."""
    lever = data.site_xpos[site_id] - data.xipos[body_id]
    return np.concatenate([force_n, np.cross(lever, force_n)])
