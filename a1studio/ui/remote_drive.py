"""The robot's own wireless remote as a drive source: its sticks become the velocity command.

A real robot's backend that has a remote offers `remote() -> RemoteState |
None` (the zenoh link to a hardware bridge does). While the drive source is
"remote", every `tick()` maps the sticks (`link.remote.drive_axes`: left
stick forward / sideways, right stick turn, with a dead zone) onto what the
current gait holds (`a1studio.drive_limits`) of `command.vx_mps`,
`command.vy_mps` and `command.wz_radps`; a stick pushed while standing switches the gait to
walk, as the page's pad does. When the remote goes silent the command goes
to zero. The remote's e-stop is not handled here: the bridge latches it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

from a1studio.drive_limits import gait_limits
from a1studio.link.remote import RemoteState, drive_axes
from a1studio.session import Session

SOURCES = {"Page": "page", "Remote": "remote"}  # label in the Drive panel -> source
AXIS_PARAMS = ("command.vx_mps", "command.vy_mps", "command.wz_radps")


@runtime_checkable
class HasRemote(Protocol):
    """A robot backend with a wireless remote."""

    def remote(self) -> RemoteState | None:
        """The remote's latest state, None when it is silent."""
        ...


def remote_of(session: Session) -> Callable[[], RemoteState | None] | None:
    """The robot's remote reader, or None when the robot has none (a simulation, embedded or bridged)."""
    robot = session.robot
    return robot.remote if robot.kind == "real" and isinstance(robot, HasRemote) else None


class RemoteDrive:
    """Writes the velocity command from the remote's sticks while `source` is "remote"."""

    def __init__(self, session: Session, read: Callable[[], RemoteState | None]):
        self.session, self.read = session, read
        self.source = "page"
        self._sent: tuple[float, ...] | None = None

    def tick(self) -> None:
        """Follow the sticks (call it 20-60 times a second); does nothing unless the source is remote."""
        if self.source != "remote":
            self._sent = None
            return
        remote = self.read()
        axes = drive_axes(remote) if remote is not None else (0.0, 0.0, 0.0)
        limits = gait_limits(str(self.session.params["command.gait"]))
        values = tuple(limits.scaled(axis, stick) for stick, axis in zip(axes, ("vx", "vy", "wz"), strict=True))
        if values == self._sent:
            return
        self._sent = values
        if any(values) and self.session.params["command.gait"] == "stand":
            self.session.set_param("command.gait", "walk", "remote")
        self.session.update_params(dict(zip(AXIS_PARAMS, values, strict=True)), "remote")
