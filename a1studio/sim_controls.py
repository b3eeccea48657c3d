"""The session's handling of a simulated robot's extras: the payload it carries, the pushes, the reset,
and the simulated world (the `sim.*` parameters) of an embedded simulation.

Only the control loop thread calls these (the session posts them as actions).
A robot without `sim_extras` (a real A1) refuses each with a clear error. A
sim bridge's world is its own (`a1studio bridge --sim --world ...`): the
`sim.*` values reach only a simulation that runs in the studio.
"""

from __future__ import annotations

import collections

import numpy as np

from a1studio.control.rotation import quat_to_rot, rot_z, yaw_of
from a1studio.params import Value, spec
from a1studio.robot import RobotState
from a1studio.sim.world import WorldConfig
from a1studio.sim_extras import PUSH_DIRECTIONS, Payload, Push, SimExtras


class SimControls:
    """Payload on/off and its values, the push log, the reset, the world; for `sim` (None: a real robot),
    `embedded` when the simulation runs in this process (not behind a bridge)."""

    def __init__(self, sim: SimExtras | None, kind: str, embedded: bool = True):
        self.sim = sim
        self.kind = kind
        self.embedded = embedded
        self.payload_on = True
        self.payload_sent: Payload | None = None  # what the robot carries; None: unknown (send ours)
        self.world_sent: WorldConfig | None = None  # the world the embedded simulation runs; None: unknown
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
        wanted = Payload(
            float(values["payload.mass_kg"]) if self.payload_on else 0.0,
            (
                float(values["payload.offset_x_m"]),
                float(values["payload.offset_y_m"]),
                float(values["payload.offset_z_m"]),
            ),
        )
        if wanted != self.payload_sent:
            self.sim.set_payload(wanted)
            self.payload_sent = wanted

    def sync_world(self, values: dict[str, Value]) -> None:
        """Put the world of the `sim.*` values into an embedded simulation if it differs; raises ParamError
        for values that make no world (nothing changes then)."""
        if self.sim is None or not self.embedded:
            return
        wanted = WorldConfig.from_values(values)
        if wanted != self.world_sent:
            self.sim.set_world(wanted)
            self.world_sent = wanted

    def push(self, push: Push) -> None:
        """Apply `push` and log it."""
        self.require("push").add_push(push)
        self.push_log.append(push)

    def reset(self, values: dict[str, Value], at: tuple[float, float, float] | None = None) -> RobotState:
        """Reset the simulation (clock at zero, pushes gone) and put the payload back; `at` = (x [m], y [m],
        yaw [rad]): standing there (see `SimExtras.reset`)."""
        state = self.require("reset").reset(at=at)
        self.push_log.clear()
        self.payload_sent = None  # a sim bridge drops the payload on reset: put ours back
        self.sync_payload(values)
        return state

    @property
    def payload(self) -> Payload:
        """The payload on the robot (none when unknown)."""
        return self.payload_sent or Payload()


def push_settings(
    values: dict[str, Value],
    direction: str | None = None,
    force_n: float | None = None,
    duration_s: float | None = None,
    point: str | None = None,
) -> tuple[tuple[float, float, float], float, str]:
    """(force vector [N, heading frame], duration [s], point) of a push; what is left out comes from the
    `push.*` values. Raises ParamError for a bad direction, point, force or duration. `heading_to_world`
    turns the force into the world frame at the tick it is applied."""
    unit = PUSH_DIRECTIONS[str(spec("push.direction").check(direction or values["push.direction"]))]
    point = str(spec("push.point").check(point or values["push.point"]))
    force = float(spec("push.force_n").check(values["push.force_n"] if force_n is None else force_n))
    duration = float(spec("push.duration_s").check(values["push.duration_s"] if duration_s is None else duration_s))
    return (force * unit[0], force * unit[1], force * unit[2]), duration, point


def heading_to_world(force_n: tuple[float, float, float], quat_wxyz: np.ndarray) -> tuple[float, float, float]:
    """A force [N] in the heading frame (x where the trunk faces, z up) in the world frame, for the trunk
    orientation `quat_wxyz` (body to world): turned by the trunk's yaw only, so "down" stays down."""
    yaw_rad = yaw_of(quat_to_rot(np.asarray(quat_wxyz, dtype=float)))
    world = rot_z(yaw_rad) @ np.asarray(force_n, dtype=float)
    return float(world[0]), float(world[1]), float(world[2])
