"""What the bridge drives: a plant (the MuJoCo A1 or the real one) and what it senses each tick.

Each control tick the bridge takes the latest `Sensed` from `plant.sense()`
(never blocking), asks the safety gate for the command, and hands it to
`plant.step(cmd, mode)`, which applies it for one tick (a simulation steps
its physics; the real robot gets a datagram, when live).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from a1studio.link.limits import RobotReading
from a1studio.link.remote import RemoteState
from a1studio.robot import JointCommand, RobotState


@dataclass(frozen=True)
class Sensed:
    """The plant's latest reading.

    `state`: in the units of `RobotState` (foot force NaN while the feet are not
    calibrated). `fresh`: a new valid reading since the last `sense()`.
    `temperature_c`: per motor [deg C], None without sensors. `robot_tick`: the
    robot's own u32 tick (0 for a sim). `foot_raw`: raw foot counts (FR, FL, RR,
    RL; zeros for a sim). `remote`: the wireless remote, None without one.
    """

    state: RobotState
    fresh: bool = True
    temperature_c: np.ndarray | None = None
    robot_tick: int = 0
    feet_calibrated: bool = True
    foot_raw: tuple[int, int, int, int] = (0, 0, 0, 0)
    remote: RemoteState | None = None

    def reading(self) -> RobotReading:
        """What the safety gate's limits look at."""
        s = self.state
        return RobotReading(s.q_rad, s.dq_radps, s.tau_est_nm, s.quat_wxyz, self.temperature_c, self.fresh)


@dataclass(frozen=True)
class LinkCounters:
    """Datagrams between the bridge and a real robot (all zero for a simulation)."""

    rx_valid: int = 0
    rx_bad: int = 0
    tx_frames: int = 0


class Plant(Protocol):
    """A robot the bridge drives one tick at a time (see the module docstring)."""

    kind: str  # "sim" or "real"
    dt_s: float

    @property
    def tick(self) -> int:
        """Steps since start (or the last sim reset)."""
        ...

    @property
    def supports_lockstep(self) -> bool:
        """Can wait for its controller, one control period per command."""
        ...

    def sense(self) -> Sensed:
        """The latest reading, never blocking."""
        ...

    def step(self, cmd: JointCommand, mode: int) -> None:
        """Apply `cmd` for one tick; `mode` is the gate's (protocol.MODES)."""
        ...

    def describe(self) -> dict:
        """Extra fields for `info`."""
        ...

    def counters(self) -> LinkCounters:
        """The robot link's datagram counters."""
        ...

    def close(self) -> None:
        """Release the robot (safe to call twice)."""
        ...


@runtime_checkable
class SimulatedPlant(Protocol):
    """A plant with the sim-only channel (``sim/*``): ground truth and JSON actions."""

    def truth(self) -> tuple:
        """(pos_m, quat_wxyz, linvel_mps, angvel_radps, ground_z_m) of the trunk, world frame."""
        ...

    def sim_actions(self) -> dict[str, Callable[[dict], dict]]:
        """The ``sim/<name>`` queryables: name -> JSON request -> JSON reply."""
        ...

    def command_accepted(self) -> None:
        """The gate accepted a new command (a reset simulation waits for the first one after the reset)."""
        ...
