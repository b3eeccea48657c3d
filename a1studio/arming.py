"""Arming, the e-stop and the deadman of the studio: whether the control loop may drive the robot.

One `ArmingControl` per session. Its rules:

- An embedded simulation starts armed (there is nothing to protect); a robot
  behind a link (`LinkedRobot`: the zenoh bridge, with its own safety gate)
  starts disarmed and is armed only by an explicit `request_arm()`.
- `request_arm()` (any thread) only asks. The control loop carries the arm
  out at its next tick boundary with `arm_if_requested()`, right before it
  sends the first command: the link is armed there, in the loop thread, so
  nothing can stand between the robot's arm and the first command (the
  bridge drops to passive if no command follows within its window).
- `disarm()` and `estop()` (any thread) act at once: the loop stops sending
  at the next tick, and the link is told right away. An e-stop latches until
  the next arm. A stop that races an arm wins: an arm whose request predates
  the stop is cancelled, and undone on the link if it got there.
- Deadman: whoever asked for the arm (a browser's client id) holds it; when
  that holder goes away (`holder_left`), the robot is disarmed.
- `robot_stopped()`: the link reported that the robot no longer accepts
  commands (e-stopped or disarmed on the robot's side); the session follows.

Messages for the page go through `report(level, text)`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable


@runtime_checkable
class LinkedRobot(Protocol):
    """A robot behind a link with its own safety gate (the zenoh bridge): it must be
    armed to accept commands, and reports the link's health."""

    def arm(self) -> object:
        """Ask the robot to accept commands (clears its latched e-stop); raises when it does not answer."""
        ...

    def disarm(self) -> object:
        """Ask the robot to stop accepting commands (it holds damping)."""
        ...

    def estop(self, source: str = "ui") -> None:
        """Latch the robot's e-stop (damping until armed again)."""
        ...

    def link_status(self) -> dict:
        """The link's health: state (connected / stale / lost), round trip, the robot's flags."""
        ...


@dataclass(frozen=True)
class Arming:
    """Whether the loop sends the controller's commands, and why not."""

    armed: bool
    estopped: bool
    reason: str  # why the session is disarmed ("" when armed)


@dataclass(frozen=True)
class _ArmRequest:
    epoch: int
    holder: Hashable | None


class ArmingControl:
    """The arming state machine of one session (see module docstring). Thread-safe."""

    def __init__(self, link: LinkedRobot | None, report: Callable[[str, str], None]):
        self.link = link
        self._report = report
        self._lock = threading.Lock()
        self._state = Arming(
            armed=link is None, estopped=False, reason="" if link is None else "not armed yet: click Arm"
        )
        self._epoch = 0  # counts stops, so an arm that raced a stop is undone
        self._request: _ArmRequest | None = None
        self.holder: Hashable | None = None  # who holds the deadman (a browser's client id), None: nobody

    @property
    def state(self) -> Arming:
        """The current arming state."""
        return self._state

    @property
    def armed(self) -> bool:
        """Whether the loop drives the robot."""
        return self._state.armed

    @property
    def estopped(self) -> bool:
        """Whether an e-stop is latched."""
        return self._state.estopped

    @property
    def reason(self) -> str:
        """Why the robot is not driven ("" while armed)."""
        return self._state.reason

    @property
    def arm_requested(self) -> bool:
        """Whether an arm request waits for the loop."""
        with self._lock:
            return self._request is not None

    # -- any thread -----------------------------------------------------------------------
    def request_arm(self, holder: Hashable | None = None) -> bool:
        """Ask the loop to arm at its next tick boundary; `holder` then holds the deadman.
        Returns False (and says so) when already armed."""
        with self._lock:
            if self._state.armed:
                self._report("info", "already armed")
                return False
            self._request = _ArmRequest(self._epoch, holder)
            return True

    def disarm(self, reason: str = "disarmed") -> None:
        """Stop driving the robot now: it holds damping. The link is told at once (raises the
        link's error if it does not answer; its watchdog then damps the robot anyway)."""
        self._stop(reason, estop=False)
        if self.link is not None:
            self.link.disarm()

    def estop(self, reason: str = "E-STOP pressed") -> None:
        """Latch an emergency stop: damping until the next arm."""
        self._stop(reason, estop=True)
        if self.link is not None:
            self.link.estop("ui")

    def holder_left(self, holder: Hashable) -> bool:
        """Deadman: `holder` went away; if it holds the arm (or asked for it), disarm. True if it did."""
        with self._lock:
            holds = holder is not None and (
                self.holder == holder or (self._request is not None and self._request.holder == holder)
            )
        if holds:
            self.disarm("deadman: the browser that armed the robot disconnected")
        return holds

    def robot_stopped(self, reason: str, estopped: bool) -> None:
        """The robot's side stopped accepting commands: follow it (the link needs no telling)."""
        self._stop(reason, estop=estopped)

    # -- the loop thread --------------------------------------------------------------------
    def drop_request(self) -> bool:
        """Forget a pending arm request (the session refuses it); True if there was one."""
        with self._lock:
            request, self._request = self._request, None
        return request is not None

    def arm_if_requested(self) -> bool:
        """Carry out a pending arm request: arm the link (if any), then the session.

        Returns True when the session has just been armed (the caller restarts the
        controller and sends the first command now). A failing link arm is raised
        (the session stays disarmed); an arm overtaken by a stop is undone and raised.
        """
        with self._lock:
            request, self._request = self._request, None
        if request is None:
            return False
        if self.link is not None:
            self.link.arm()
        with self._lock:
            raced = self._epoch != request.epoch
            if not raced:
                self._state = Arming(armed=True, estopped=False, reason="")
                self.holder = request.holder
            estopped = self._state.estopped
        if raced:  # a stop came in while the robot was being armed: the stop wins
            if self.link is not None:
                if estopped:
                    self.link.estop("ui")
                else:
                    self.link.disarm()
            raise RuntimeError("arming cancelled: a stop came in at the same time")
        self._report("info", "armed: the controller drives the robot")
        return True

    # -- internals ----------------------------------------------------------------------------
    def _stop(self, reason: str, estop: bool) -> None:
        with self._lock:
            self._epoch += 1
            self._request = None
            self.holder = None
            estopped = estop or self._state.estopped
            self._state = Arming(armed=False, estopped=estopped, reason=reason)
        self._report(
            "warning", f"{'E-STOP latched' if estop else 'disarmed'}: {reason} (the robot holds damping until armed)"
        )
