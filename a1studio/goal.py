"""Click to go: a goal-seeking law on top of the velocity command.

Given the trunk's planar pose (x, y [m], yaw [rad]) and a goal (x, y [m] and
optionally a yaw [rad]) in the same frame, `goal_command` gives the operator
velocity command (vx forward, vy left [m/s], in the heading frame; wz
counter-clockwise [rad/s]). With e = (e_x, e_y) the goal seen from the
trunk (heading frame), d = |e| and the bearing b = atan2(e_y, e_x):

- far (d > `final_m`): turn toward the goal, wz = k_yaw b; walk only while
  the goal is ahead (|b| <= `turn_first_deg`), vx = min(k_v d, v_max) cos b,
  vy = 0 (slowing down on the way in: k_v d falls with d);
- near (`position_tol_m` < d <= `final_m`): stop turning (wz = 0) and step
  straight there, (vx, vy) = k_v e scaled down as a whole until vx and vy
  are inside their limits (the direction is kept);
- at the spot (d <= `position_tol_m`): with a goal yaw, turn to it,
  wz = k_yaw (yaw_goal - yaw), turning in place (a drift off the spot
  is stepped back as when near); without one, or once |yaw_goal - yaw| <= `yaw_tol_deg`, the goal is
  reached: the command is zero and the robot stands.

Every speed is limited to what the gait holds (`GoalLaw.limits`): the walk
to `walk_speed_mps` (the walk falls at >= 0.3 m/s), the trot to
`trot_speed_mps`, both to `lateral_speed_mps` sideways and `yaw_rate_radps`
turning. A goal given while standing walks (as the page's pad does).
Gains, tolerances and limits are the registry's `goal.*` parameters.

`GoalDrive` keeps one goal and its phase. The goal is given in the frame
the robot is shown in (the simulation's world; on hardware the estimator's
odometry frame, which the scene shows) and moved once, when it is set, into
the odometry frame of the estimate by the offset between the shown pose and
the estimated one; from then on only the estimate steers (a real robot has
nothing else), so estimator drift is goal error, measured as such. What
steers is the estimated trunk less the walk's planned shift over its
support triangles (`steered_pose`): standing, the trunk goes back over the
middle of its feet, so that is the point that has to reach the goal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from a1studio.control.controller import Controller
from a1studio.control.rotation import quat_to_rot, yaw_of
from a1studio.params import Value

Phase = Literal["turn", "walk", "near", "align", "reached"]


@dataclass(frozen=True)
class Pose2:
    """A planar trunk pose: position [m] and yaw [rad, counter-clockwise from +x]."""

    x_m: float
    y_m: float
    yaw_rad: float

    @classmethod
    def of(cls, pos_m: np.ndarray, quat_wxyz: np.ndarray) -> Pose2:
        """The planar pose of a trunk at `pos_m` [m] with orientation `quat_wxyz` (body -> frame)."""
        return cls(float(pos_m[0]), float(pos_m[1]), yaw_of(quat_to_rot(quat_wxyz)))


@dataclass(frozen=True)
class Goal:
    """Where to go: a point [m] and optionally the yaw to face there [rad]."""

    x_m: float
    y_m: float
    yaw_rad: float | None = None

    @classmethod
    def parse(cls, text: str) -> Goal:
        """`X,Y` or `X,Y,YAW`: metres, and the yaw in degrees (ValueError naming the problem)."""
        parts = [p.strip() for p in text.split(",")]
        if len(parts) not in (2, 3):
            raise ValueError(f"expected X,Y or X,Y,YAW (metres, degrees), got {text!r}")
        numbers = []
        for part in parts:
            try:
                number = float(part)
            except ValueError:
                raise ValueError(
                    f"expected X,Y or X,Y,YAW (metres, degrees), {part!r} of {text!r} is no number"
                ) from None
            if not math.isfinite(number):
                raise ValueError(f"expected finite numbers in X,Y[,YAW], got {text!r}")
            numbers.append(number)
        return cls(numbers[0], numbers[1], math.radians(numbers[2]) if len(numbers) == 3 else None)

    def to_list(self) -> list[float]:
        """[x, y] or [x, y, yaw in degrees]: what `--goal` takes (and a scenario's JSON holds)."""
        return [self.x_m, self.y_m] + ([] if self.yaw_rad is None else [math.degrees(self.yaw_rad)])

    @classmethod
    def from_list(cls, values: list[float] | tuple[float, ...]) -> Goal:
        """The goal of `to_list`."""
        return cls.parse(",".join(repr(float(v)) for v in values))


@dataclass(frozen=True)
class GaitLimits:
    """The largest command a gait holds: forward/back [m/s], sideways [m/s], yaw rate [rad/s]."""

    speed_mps: float
    lateral_mps: float
    yaw_rate_radps: float


@dataclass(frozen=True)
class GoalLaw:
    """The law's gains, tolerances and limits (module docstring; the registry's `goal.*`)."""

    speed_gain_per_s: float = 0.8
    yaw_gain_per_s: float = 1.5
    turn_first_deg: float = 30.0
    final_m: float = 0.25
    position_tol_m: float = 0.03
    yaw_tol_deg: float = 3.0
    walk_speed_mps: float = 0.2
    trot_speed_mps: float = 0.4
    lateral_speed_mps: float = 0.08
    yaw_rate_radps: float = 0.25

    @classmethod
    def from_values(cls, values: dict[str, Value]) -> GoalLaw:
        """The law of a set of parameter values."""
        return cls(**{name: float(values[f"goal.{name}"]) for name in cls.__dataclass_fields__})

    def limits(self, gait: str) -> GaitLimits:
        """What `gait` holds (standing: the walk's, since a goal given while standing walks)."""
        speed = self.trot_speed_mps if gait == "trot" else self.walk_speed_mps
        return GaitLimits(speed, self.lateral_speed_mps, self.yaw_rate_radps)


@dataclass(frozen=True)
class GoalCommand:
    """One step of the law: heading-frame velocity [m/s], yaw rate [rad/s], the gait to use (the one given, walk
    instead of stand, stand once reached), the phase, and the distance [m] and yaw error [rad] (0 without a goal
    yaw) that led to it."""

    vx_mps: float
    vy_mps: float
    wz_radps: float
    gait: str
    phase: Phase
    distance_m: float
    yaw_err_rad: float


def wrap_rad(angle: float) -> float:
    """`angle` wrapped into [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _clip(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


def _step_toward(ex: float, ey: float, law: GoalLaw, limits: GaitLimits) -> tuple[float, float]:
    """(vx, vy) = k_v e, scaled down as a whole into the limits."""
    vx, vy = law.speed_gain_per_s * ex, law.speed_gain_per_s * ey
    scale = min(1.0, limits.speed_mps / abs(vx) if vx else 1.0, limits.lateral_mps / abs(vy) if vy else 1.0)
    return vx * scale, vy * scale


def goal_command(pose: Pose2, goal: Goal, law: GoalLaw, gait: str) -> GoalCommand:
    """The velocity command toward `goal` from `pose` (same frame) for `gait` (module docstring)."""
    limits = law.limits(gait)
    moving = "walk" if gait == "stand" else gait
    dx, dy = goal.x_m - pose.x_m, goal.y_m - pose.y_m
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    ex, ey = c * dx + s * dy, -s * dx + c * dy  # the goal seen from the trunk, heading frame
    distance = math.hypot(ex, ey)
    yaw_err = 0.0 if goal.yaw_rad is None else wrap_rad(goal.yaw_rad - pose.yaw_rad)
    if distance > law.final_m:
        bearing = math.atan2(ey, ex)
        wz = _clip(law.yaw_gain_per_s * bearing, limits.yaw_rate_radps)
        if abs(bearing) > math.radians(law.turn_first_deg):
            return GoalCommand(0.0, 0.0, wz, moving, "turn", distance, yaw_err)
        vx = min(law.speed_gain_per_s * distance, limits.speed_mps) * math.cos(bearing)
        return GoalCommand(vx, 0.0, wz, moving, "walk", distance, yaw_err)
    if distance > law.position_tol_m:
        vx, vy = _step_toward(ex, ey, law, limits)
        return GoalCommand(vx, vy, 0.0, moving, "near", distance, yaw_err)
    if abs(yaw_err) > math.radians(law.yaw_tol_deg):
        wz = _clip(law.yaw_gain_per_s * yaw_err, limits.yaw_rate_radps)
        return GoalCommand(0.0, 0.0, wz, moving, "align", distance, yaw_err)
    return GoalCommand(0.0, 0.0, 0.0, "stand", "reached", distance, yaw_err)


def to_odometry(goal: Goal, shown: Pose2, estimate: Pose2) -> Goal:
    """`goal`, given in the frame the robot is shown in (where it stands at `shown`), in the estimate's frame
    (where the same robot stands at `estimate`): the planar rigid motion that takes `shown` onto `estimate`."""
    turn = wrap_rad(estimate.yaw_rad - shown.yaw_rad)
    c, s = math.cos(turn), math.sin(turn)
    dx, dy = goal.x_m - shown.x_m, goal.y_m - shown.y_m
    yaw = None if goal.yaw_rad is None else wrap_rad(goal.yaw_rad + turn)
    return Goal(estimate.x_m + c * dx - s * dy, estimate.y_m + s * dx + c * dy, yaw)


def steered_pose(controller: Controller, quat_wxyz: np.ndarray) -> Pose2:
    """The pose the law steers: the estimated trunk (odometry frame) less the walk's planned side-to-side shift
    of the trunk over its support triangles (which goes back to zero when the robot stands), so the spot it
    stops at is where it stands."""
    out = controller.output
    shift = out.desired_pos_m[:2] - controller.trajectory.base_xy_m
    return Pose2.of(controller.estimator.pos_m[:2] - shift, quat_wxyz)


class GoalDrive:
    """One goal at a time and the law's latest step (module docstring)."""

    def __init__(self, law: GoalLaw):
        self.law = law
        self.goal: Goal | None = None  # as given (the shown frame)
        self._target: Goal | None = None  # in the estimate's frame
        self.anchor: tuple[Pose2, Pose2] | None = None  # the shown pose and the estimate the goal was moved by
        self.last: GoalCommand | None = None

    @property
    def active(self) -> bool:
        """Whether a goal is being driven to (set, not yet reached or cancelled)."""
        return self._target is not None

    def set(self, goal: Goal, shown: Pose2, estimate: Pose2) -> None:
        """Drive to `goal` (in the shown frame), the robot being at `shown` there and at `estimate` in the
        estimate's frame."""
        self.goal, self._target, self.last = goal, to_odometry(goal, shown, estimate), None
        self.anchor = (shown, estimate)

    def cancel(self) -> None:
        """Forget the goal (the command is left as it is: whoever cancels sets it)."""
        self.goal = self._target = None

    def step(self, estimate: Pose2, gait: str) -> GoalCommand | None:
        """The command toward the goal from `estimate`; None without a goal. The step that reaches it
        ("reached", a zero command) also ends it."""
        if self._target is None:
            return None
        self.last = goal_command(estimate, self._target, self.law, gait)
        if self.last.phase == "reached":
            self._target = None
        return self.last
