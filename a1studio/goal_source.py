"""Click to go as a drive source: the goal-seeking law writes the session's velocity command.

Like the page's pad and the robot's remote (ui/drive.py, ui/remote_drive.py),
`GoalSource.tick()` (20-60 times a second) writes `command.vx_mps`,
`command.vy_mps`, `command.wz_radps` and `command.gait` through
`Session.update_params` (source "goal"); the law is a1studio.goal's, steered
from the session's latest `Frame` (the estimate, less the walk's shift).

The goal ends when it is reached (the robot stands; "goal reached" in the
messages) or is cancelled: by `cancel()`, and by the source itself when any
other input changed one of those four values since its last write (a key, a
pad button, a slider, the remote: any manual drive input), when the robot
is disarmed or fell, or when the estimate no longer sits where the goal was
anchored (`RELOCATED_M`: a reset or a recovery moved the robot).
"""

from __future__ import annotations

import math
import threading

from a1studio.goal import Goal, GoalCommand, GoalDrive, GoalLaw, Pose2, to_odometry
from a1studio.params import Value
from a1studio.session import Session

COMMAND_PARAMS = ("command.vx_mps", "command.vy_mps", "command.wz_radps", "command.gait")
RELOCATED_M = 0.5  # the estimate this far from where the anchoring puts the shown robot: it was moved


class GoalSource:
    """Drives the session to one goal at a time (module docstring)."""

    def __init__(self, session: Session):
        self.session = session
        self.drive = GoalDrive(GoalLaw.from_values(session.params.snapshot()))
        self.ended = ""  # why the last goal ended ("reached", "cancelled: ..."), "" while one is driven
        self._lock = threading.Lock()
        self._sent: dict[str, Value] | None = None

    @property
    def goal(self) -> Goal | None:
        """The goal being driven to (the scene's frame), None without one."""
        with self._lock:
            return self.drive.goal if self.drive.active else None

    @property
    def last(self) -> GoalCommand | None:
        """The law's latest step (its phase, the distance left)."""
        return self.drive.last

    def go(self, goal: Goal) -> None:
        """Drive to `goal`, given in the frame the scene draws the robot in (the simulation's world, or the
        estimator's odometry frame on a real robot)."""
        frame = self.session.frame
        with self._lock:
            self.drive.set(goal, frame.shown, frame.estimate)
            self._sent, self.ended = None, ""
        self._write_step()

    def cancel(self, reason: str = "cancelled") -> None:
        """End the goal; the command is left as it is (whoever cancels sets it)."""
        with self._lock:
            if not self.drive.active:
                return
            self.drive.cancel()
            self._sent, self.ended = None, f"cancelled: {reason}"
        self.session.messages.add("info", f"go to: {reason}")

    def tick(self) -> None:
        """Write the law's next command, or cancel (module docstring); does nothing without a goal."""
        if not self.drive.active:
            return
        reason = self._cancel_reason()
        if reason:
            self.cancel(reason)
            return
        self._write_step()

    def _cancel_reason(self) -> str:
        session = self.session
        if self._sent is not None and any(session.params[k] != v for k, v in self._sent.items()):
            return "manual drive input"
        if session.fallen:
            return "the robot fell"
        if not session.arming.armed:
            return "the robot is disarmed"
        if self._moved(session.frame.shown, session.frame.estimate):
            return "the robot was moved (reset)"
        return ""

    def _moved(self, shown: Pose2, estimate: Pose2) -> bool:
        """Whether the shown robot, carried into the estimate's frame as the goal was, is far from the estimate."""
        if self.drive.anchor is None:
            return False
        expected = to_odometry(Goal(shown.x_m, shown.y_m), *self.drive.anchor)
        return math.hypot(expected.x_m - estimate.x_m, expected.y_m - estimate.y_m) > RELOCATED_M

    def _write_step(self) -> None:
        with self._lock:
            self.drive.law = GoalLaw.from_values(self.session.params.snapshot())  # the panel's gains, live
            step = self.drive.step(self.session.frame.steered, str(self.session.params["command.gait"]))
            if step is None:
                return
            values: dict[str, Value] = {
                "command.vx_mps": step.vx_mps,
                "command.vy_mps": step.vy_mps,
                "command.wz_radps": step.wz_radps,
                "command.gait": step.gait,
            }
            expected, reached = self._sent or {}, step.phase == "reached"
            manual = values != self._sent and not self.session.update_params_if(values, expected, "goal")
            if manual or reached:  # manual: another input wrote between the check and this write
                self.drive.cancel()
                self._sent, self.ended = None, "cancelled: manual drive input" if manual else "reached"
            else:
                self._sent = values
        if manual:
            self.session.messages.add("info", "go to: manual drive input")
        elif reached:
            self.session.messages.add("info", f"go to: goal reached ({step.distance_m * 100:.1f} cm by the estimate)")
