"""The session's handling of a simulated robot's extras: the payload it carries, the pushes, the reset.

Only the control loop thread calls these (the session posts them as actions).
A robot without `sim_extras` (a real A1) refuses each with a clear error.
"""

from __future__ import annotations

import collections

from a1studio.params import Value
from a1studio.robot import RobotState
from a1studio.sim_extras import Payload, Push, SimExtras


class SimControls:
    """Payload on/off and its values, the push log, the reset; for `sim` (None: a real robot)."""

    def __init__(self, sim: SimExtras | None, kind: str):
        self.sim = sim
        self.kind = kind
        self.payload_on = True
        self.payload_sent: Payload | None = None  # what the robot carries; None: unknown (send ours)
        self.push_log: collections.deque[Push] = collections.deque(maxlen=20)

    def require(self, what: str) -> SimExtras:
        """The sim extras, or RuntimeError naming `what` needs them."""
        if self.sim is None:
            raise RuntimeError(f"{what} needs a simulated robot (this one is {self.kind!r})")
        return self.sim

    def sync_payload(self, values: dict[str, Value]) -> None:
        """Put the payload of the `payload.*` values (or none, when off) on the robot if it differs."""
        if self.sim is None:
            return
        wanted = Payload(float(values["payload.mass_kg"]) if self.payload_on else 0.0,
                         (float(values["payload.offset_x_m"]), float(values["payload.offset_y_m"]),
                          float(values["payload.offset_z_m"])))
        if wanted != self.payload_sent:
            self.sim.set_payload(wanted)
            self.payload_sent = wanted

    def push(self, push: Push) -> None:
        """Apply `push` and log it."""
        self.require("push").add_push(push)
        self.push_log.append(push)

    def reset(self, values: dict[str, Value]) -> RobotState:
        """Reset the simulation (clock at zero, pushes gone) and put the payload back."""
        state = self.require("reset").reset()
        self.push_log.clear()
        self.payload_sent = None  # a sim bridge drops the payload on reset: put ours back
        self.sync_payload(values)
        return state

    @property
    def payload(self) -> Payload:
        """The payload on the robot (none when unknown)."""
        return self.payload_sent or Payload()
