"""Fall detection: the one rule for "the robot is down", and the session's latch on it.

The rule (`is_fallen`): the trunk is lower than `fall.min_height_m` above the
ground below it, or its roll or pitch (ZYX Euler angles, world frame) exceeds
`fall.max_tilt_deg`. The scenarios end a run on it; the studio's session
checks it while the controller drives the robot (`FallWatch`, every
`CHECK_EVERY_TICKS`) and, once it holds, latches "fallen" until the
operator recovers the robot.

What the watch looks at (`trunk_height_and_rpy`): a simulated robot's ground
truth (trunk pose and the terrain below it, ray-cast every
`GROUND_EVERY_TICKS`), else the estimate a real robot has: the estimator's
trunk height above the ground under its pinned feet and the IMU attitude.

Units: metres, degrees (limits), radians (angles), N m s/rad (damping).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from a1studio.control.estimator import StateEstimator
from a1studio.control.rotation import quat_to_rot, rpy_from_rot
from a1studio.params import Value, defaults
from a1studio.robot import RobotState
from a1studio.sim_extras import SimExtras

CHECK_EVERY_TICKS = 5  # look this often (5 ms at 1 kHz: a fall takes a few hundred ms; a look costs ~10 us)
GROUND_EVERY_TICKS = 20  # the terrain height under the trunk changes slowly: ray-cast this often


@dataclass(frozen=True)
class FallLimits:
    """Where a robot counts as fallen (the `fall.*` parameters) and the joint damping then held."""

    min_height_m: float
    max_tilt_deg: float
    damping_kd_nms_per_rad: float

    @classmethod
    def from_values(cls, values: Mapping[str, Value]) -> FallLimits:
        """The limits of a set of parameter values (registry defaults for what is missing)."""
        v = defaults() | dict(values)
        return cls(
            float(v["fall.min_height_m"]), float(v["fall.max_tilt_deg"]), float(v["fall.damping_kd_nms_per_rad"])
        )


DEFAULT_LIMITS = FallLimits.from_values({})


def is_fallen(height_m: float, rpy_rad: np.ndarray, limits: FallLimits = DEFAULT_LIMITS) -> bool:
    """Whether a trunk `height_m` above the ground with attitude `rpy_rad` (roll, pitch, yaw) is down."""
    return bool(
        height_m < limits.min_height_m or math.degrees(max(abs(rpy_rad[0]), abs(rpy_rad[1]))) > limits.max_tilt_deg
    )


@dataclass(frozen=True)
class Fall:
    """A latched fall: when [s, tick] and how the trunk was [m, deg] at the tick it was seen."""

    time_s: float
    tick: int
    height_m: float
    roll_deg: float
    pitch_deg: float

    def text(self) -> str:
        """The page's message."""
        return (
            f"robot fell at {self.time_s:.3f} s: trunk {self.height_m:.3f} m above the ground, roll "
            f"{self.roll_deg:+.0f} deg, pitch {self.pitch_deg:+.0f} deg; holding damping, click Recover"
        )


class FallWatch:
    """The latch of one session: `check` every controller tick, `clear` on recovery. Loop thread only."""

    def __init__(self, sim: SimExtras | None):
        self.sim = sim
        self.fall: Fall | None = None
        self._ground_z_m: float | None = None

    @property
    def fallen(self) -> bool:
        """Whether a fall is latched."""
        return self.fall is not None

    def check(self, state: RobotState, estimator: StateEstimator, tick: int, limits: FallLimits) -> Fall | None:
        """Latch a fall if the robot is down now (looked at on ticks that are multiples of `CHECK_EVERY_TICKS`);
        returns the new fall (None when none, not looked at, or already latched)."""
        if self.fall is not None or tick % CHECK_EVERY_TICKS:
            return None
        height_m, rpy = self.trunk_height_and_rpy(state, estimator, tick)
        if not is_fallen(height_m, rpy, limits):
            return None
        self.fall = Fall(state.time_s, tick, height_m, math.degrees(rpy[0]), math.degrees(rpy[1]))
        return self.fall

    def clear(self) -> None:
        """Forget the fall (and the terrain height, the robot may stand elsewhere now)."""
        self.fall = None
        self._ground_z_m = None

    def trunk_height_and_rpy(self, state: RobotState, estimator: StateEstimator, tick: int) -> tuple[float, np.ndarray]:
        """Trunk height above the ground [m] and (roll, pitch, yaw) [rad]: ground truth in a simulation, the
        estimate otherwise (see module docstring)."""
        if self.sim is None:
            return (float(estimator.pos_m[2] - estimator.ground_height_m()), rpy_from_rot(quat_to_rot(state.quat_wxyz)))
        pose = self.sim.true_pose()
        if self._ground_z_m is None or tick % GROUND_EVERY_TICKS == 0:
            self._ground_z_m = self.sim.ground_height_m(pose.pos_m)
        return float(pose.pos_m[2] - self._ground_z_m), rpy_from_rot(quat_to_rot(pose.quat_wxyz))
